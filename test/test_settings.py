

def test_one_seed_split_gives_every_command_the_same_world():
    from btac_ros.cli import graph, robot_cli, robot_life
    from btac_ros.core.settings import split_seed
    for seed in (0, 5, 1000):
        world, learner = split_seed(seed)
        assert graph.seeds(seed) == (world, int(learner.generate_state(1)[0]))
        assert robot_life.life_seeds(seed)[0] == robot_cli.run_seeds(seed)[0] == world
