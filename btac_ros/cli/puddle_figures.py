"""Learning-curve figures for the puddle-world sweep (paper Figs. 7, 8, 10, 11, 12)."""
from btac_ros.cli.figures import pyplot

TITLES = {
    'btac': 'Binary-tree actor-critic (paper Fig. 7)',
    'flat': 'Flat (Boltzmann) actor-critic (paper Fig. 8)',
    'btac-random': 'Binary-tree actor-critic, randomly labelled actions (paper Fig. 10)',
    'q': 'Q-learning, epsilon-greedy (paper Fig. 11)',
    'sarsa': 'SARSA(lambda), epsilon-greedy (paper Fig. 12)',
}


def plot_curves(path, algorithm, curves, optimum, n_runs):
    """Write a PNG: cost vs trial (log y), one line per m, the optimum as dashed lines.

    ``curves`` maps m -> (trials, mean cost); ``optimum`` maps m -> floor.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=110)
    for i, m in enumerate(sorted(curves)):
        trials, mean = curves[m]
        color = f'C{i % 10}'
        ax.plot(trials, mean, color=color, lw=1.2, label=f'm = {m}')
        if m in optimum:
            ax.axhline(optimum[m], color=color, ls='--', lw=0.8)
    ax.set_yscale('log')
    ax.set_xlabel('Trial')
    ax.set_ylabel(f'Cost (mean of {n_runs} runs)')
    ax.set_title(TITLES.get(algorithm, algorithm), fontsize=9)
    ax.plot([], [], color='0.3', ls='--', lw=0.8, label='optimum (DP)')
    ax.legend(fontsize=8, ncol=2)
    ax.grid(True, which='both', alpha=0.25)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
