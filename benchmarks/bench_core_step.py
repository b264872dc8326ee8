"""Benchmark the core learner step: sample + TD update of critic and actor (sec. 3.3 steps 3-7).

Usage::

    python benchmarks/bench_core_step.py                          # N = 2 and N = 8 (~1 min)
    python benchmarks/bench_core_step.py --baseline /tmp/baseline  # + N = 2 of another tree

Prints the median and 99th percentile, in microseconds of wall and of thread CPU time, of one
``ActorCritic`` step (features computed beforehand, outside the timing) on a run whose state
is the previous action (the commanded target of sec. 5) and whose reward is random:

* N = 2, P = 8, Fig. 6 tile coding (140 features): the dense BTAC tree (alternating) and the
  flat softmax, through ``step`` (input checked) and ``step_trusted``;
* N = 8, P = 8 (16.7 million joint actions), the hashed coder (``--coding pairs``: Robot C's
  default): BTAC in each layout, and flat-factored, through ``step_trusted``; for the trees
  also the store's entries, live traces and bytes at the end.

``--baseline PATH`` runs the N = 2 part again in a subprocess with PATH first on PYTHONPATH (a
checkout of another version; that part uses only ``step``, present in every version), so the
two are measured in the same run. On a shared machine wall times include waiting for the CPU;
the load average is printed, and the CPU times are the steadier figure.
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np


def time_steps(agent, features, rng, steps, trusted):
    """Return (wall us, cpu us) arrays of ``steps`` learner steps after 10 % warm-up."""
    warm = steps // 10
    a = agent.start(features(0))
    wall = np.empty(steps + warm)
    cpu = np.empty(steps + warm)
    rewards = rng.normal(size=steps + warm).tolist()
    for t in range(steps + warm):
        x = features(a)
        w0, c0 = time.perf_counter_ns(), time.thread_time_ns()
        if trusted:
            a = agent.step_trusted(rewards[t], *x)
        else:
            a = agent.step(rewards[t], x)
        cpu[t] = time.thread_time_ns() - c0
        wall[t] = time.perf_counter_ns() - w0
    return wall[warm:] / 1e3, cpu[warm:] / 1e3


def two_joints(steps, trusted_too):
    """Return {label: (wall, cpu)} of the N = 2 learners (only APIs every version has)."""
    from btac_ros.core.actor_critic import ActorCritic
    from btac_ros.core.softmax_policy import SoftmaxPolicy
    from btac_ros.core.tile_coding import TileCoder
    from btac_ros.core.tree_policy import BinaryTreePolicy
    coder = TileCoder()
    cells = [coder.active((np.array(divmod(s, 8)) + 0.5) / 8) for s in range(64)]
    out = {}
    for name, make in (('btac', lambda: BinaryTreePolicy.grid((8, 8), 140)),
                       ('flat', lambda: SoftmaxPolicy(64, 140))):
        for trusted in (False, True) if trusted_too else (False,):
            agent = ActorCritic(make(), 140, gamma=0.9, alpha_pi=0.1, rng=0)
            label = f'N=2 {name} ' + ('step_trusted' if trusted else 'step')
            out[label] = time_steps(agent, cells.__getitem__, np.random.default_rng(0), steps,
                                    trusted)
    return out


def eight_joints(steps, coding='hashed'):
    """Return {label: (wall, cpu[, entries, live, MB])} of the N = 8 learners (trusted steps)."""
    from btac_ros.core.agents import make_agent, TREE_LAYOUTS
    from btac_ros.core.state_coding import make_coder, state_point
    shape = (8,) * 8
    coder = make_coder(coding, shape)
    cache = {}

    def features(a):
        x = cache.get(a)
        if x is None:
            x = cache[a] = coder.active(state_point(np.unravel_index(a, shape), 8))
        return x
    out = {}
    for algorithm, layout in [('btac', lay) for lay in TREE_LAYOUTS] + [('flat-factored', '')]:
        agent = make_agent(algorithm, layout or 'alternating', shape, coder.n_features, rng=0)
        label = f'N=8 {coding} {algorithm} {layout}'.rstrip() + ' step_trusted'
        out[label] = time_steps(agent, features, np.random.default_rng(0), steps, True)
        if algorithm == 'btac':
            store = agent.policy.store
            out[label] += (store.n_entries, store.n_live, store.nbytes() / 1e6)
    return out


BLOCK = 250  # steps per block of the 'best block' figure


def _best(cpu):
    return cpu[:cpu.size // BLOCK * BLOCK].reshape(-1, BLOCK).mean(axis=1).min()


def summary(result):
    """Return 'label: wall median/p99, cpu median/p99/best block mean' lines (us).

    The best block (lowest mean CPU time over BLOCK consecutive steps) is the figure least
    moved by other processes on a shared machine.
    """
    lines = []
    for label, (wall, cpu, *store) in result.items():
        extra = f'  (store: {store[0]} entries, {store[1]} live, {store[2]:.0f} MB)' \
            if store else ''
        best = _best(cpu)
        lines.append(f'{label:36s} wall median {np.median(wall):7.1f} p99 '
                     f'{np.percentile(wall, 99):7.1f}   cpu median {np.median(cpu):7.1f} mean '
                     f'{cpu.mean():7.1f} p99 {np.percentile(cpu, 99):7.1f} best block '
                     f'{best:7.1f} us{extra}')
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--steps', type=int, default=5000, help='timed steps per learner')
    parser.add_argument('--baseline', default=None,
                        help='path of another checkout: time its N = 2 step() too')
    parser.add_argument('--repeat', type=int, default=3,
                        help='with --baseline: alternating rounds of the two trees (3)')
    parser.add_argument('--coding', choices=('hashed', 'pairs'), default='hashed',
                        help="N = 8 state coder: 'hashed' (8 active features) or 'pairs' (56, "
                             "Robot C's default)")
    parser.add_argument('--two-joints-json', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.two_joints_json:
        import btac_ros
        result = two_joints(args.steps, trusted_too=False)
        print(json.dumps({'package': btac_ros.__file__,
                          'times': {k: [w.tolist(), c.tolist()] for k, (w, c) in result.items()}}))
        return
    print(f'load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs; '
          f'{args.steps} timed steps each')
    here = two_joints(args.steps, trusted_too=True)
    if args.baseline:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [args.baseline] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep)
                               if p]))
        ratios, best = {}, {}
        for rep in range(args.repeat):
            # Alternate the two trees so that both see the same machine load.
            if rep:
                here = two_joints(args.steps, trusted_too=True)
            done = subprocess.run([sys.executable, __file__, '--two-joints-json', '--steps',
                                   str(args.steps)], env=env, capture_output=True, text=True,
                                  check=True, cwd=args.baseline)
            reply = json.loads(done.stdout)
            other = {k: tuple(np.array(v) for v in wc) for k, wc in reply['times'].items()}
            print(f"round {rep + 1}: N = 2, {args.baseline} (package {reply['package']}):")
            print('\n'.join('  ' + line for line in summary(other)))
            print(f'round {rep + 1}: N = 2, this tree:')
            print('\n'.join('  ' + line for line in summary(here)))
            for label in other:
                ratios.setdefault(label, []).append(np.median(here[label][1])
                                                    / np.median(other[label][1]))
                best.setdefault(label, []).append((_best(here[label][1]),
                                                   _best(other[label][1])))
        for label, r in ratios.items():
            mine, theirs = np.array(best[label]).min(axis=0)
            print(f'{label}: cpu median this / baseline = {np.median(r):.2f} (median of '
                  f'{len(r)} rounds: {", ".join(f"{x:.2f}" for x in r)}); best block '
                  f'{mine:.1f} / {theirs:.1f} us = {mine / theirs:.2f}')
    else:
        print('\n'.join(summary(here)))
    print(f'load average {os.getloadavg()[0]:.2f}')
    print('\n'.join(summary(eight_joints(args.steps, args.coding))))
    print(f'load average {os.getloadavg()[0]:.2f}')


if __name__ == '__main__':
    main()
