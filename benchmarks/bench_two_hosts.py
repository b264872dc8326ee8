"""Learner and simulator on two hosts: lockstep throughput and step time under faults.

Runs ``btac graph`` on one host, then on two hosts (network namespaces joined by a veth
pair, :mod:`btac_ros.cli.hosts`) with no fault, 5 % packet loss, 20 ms delay (each
way) and a 3 s link cut in the middle of the run, and prints for each: the learner's
steps/s between its first and last step, the mean wall time per step (one lockstep round
trip: simulator step, learner step, two crossings of the link), the learner's
observation-to-command latency p50/p99, the re-sent commands and STALE events, and whether
``steps.csv`` is identical to the one-host run's (same seed; the default learner
parameters). Loss and delay use ``tc netem`` where the kernel has it, else the harness's
relay namespace.

    .venv/bin/python benchmarks/bench_two_hosts.py --steps 1000 --fault-steps 200
"""
import argparse
import json
import os
import pathlib
import sys
import tempfile

from btac_ros.cli import graph, hosts


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=1000, help='steps without loss/delay')
    parser.add_argument('--fault-steps', type=int, default=200, help='steps with loss/delay')
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args(argv)
    reason = hosts.unavailable()
    if reason:
        print(f'bench_two_hosts: skipped: {reason}')
        return 0
    netem = hosts.netem_unavailable()
    root = pathlib.Path(tempfile.mkdtemp(prefix='bench_two_hosts_'))
    load_before = os.getloadavg()
    rows = []

    def run(name, steps, net=None, fault=None, cut_at=None):
        out = root / name
        cut = []

        def on_step(done):
            if cut_at is not None and done >= cut_at and not cut:
                cut.append(net.cut_later(3.0))
        if fault:
            net.impair(**fault)
        code, wall = graph.run_graph(graph.GraphRun(
                'a', steps, args.seed, out, progress=False, net=net,
                on_step=on_step if cut_at is not None else None))
        if cut:
            cut[0].join()
        if fault:
            net.impair()
        if code != 0:
            raise SystemExit(f'{name}: learner exited with {code}; see {out / "learner.log"}')
        info = json.loads((out / 'summary.json').read_text())
        steps_csv = (out / 'steps.csv').read_bytes()
        reference = (root / 'one host' / 'steps.csv').read_bytes()
        same = steps_csv == reference[:len(steps_csv)] if name != 'one host' else True
        lat = info['latency_ms']
        rows.append((name, info['steps'], info['steps_per_s'], 1e3 * info['stepping_s']
                     / max(info['steps'] - 1, 1), lat['p50'], lat['p99'],
                     info['counters']['resent_commands'], info['counters']['stale_events'],
                     same, wall))
        print(f'  {name}: {rows[-1][2]:.0f} steps/s', flush=True)

    run('one host', args.steps)
    with hosts.TwoHosts(relay=netem is not None) as net:
        run('two hosts', args.steps, net)
        run('5 % loss', args.fault_steps, net, fault={'loss': 0.05})
        run('20 ms delay', args.fault_steps, net, fault={'delay': 0.02})
        run('3 s cut', args.steps, net, cut_at=args.steps // 3)
    how = 'tc netem' if netem is None else f'the relay namespace ({netem})'
    print(f'bench_two_hosts: robot a, lockstep, seed {args.seed}; loss and delay by {how}')
    print(f'  {"case":<12} {"steps":>5} {"steps/s":>8} {"ms/step":>8} {"p50 ms":>7} '
          f'{"p99 ms":>7} {"resent":>6} {"STALE":>5}  same steps.csv  wall s')
    for name, n, sps, ms, p50, p99, resent, stale, same, wall in rows:
        print(f'  {name:<12} {n:>5} {sps:>8.1f} {ms:>8.2f} {p50:>7.3f} {p99:>7.3f} '
              f'{resent:>6} {stale:>5}  {"yes" if same else "no":<14} {wall:.1f}')
    print("  (ms/step: wall time per lockstep round trip; p50/p99: the learner's own "
          'observation-to-command latency)')
    print(f'  load average before/after (1 min): {load_before[0]:.2f} / '
          f'{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores')
    print(f'  run folders: {root}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
