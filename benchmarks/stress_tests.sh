#!/usr/bin/env bash
# Run the ROS test files N times while K busy loops hold the CPU; print failures per test.
#
#   bash benchmarks/stress_tests.sh [-n N] [-k K] [TEST_FILE ...]
#
# Defaults: N = 5 runs, K = 2 busy loops, the four ROS-heavy files below. Each run's junit
# report and output go to runs/stress/run<i>.{xml,log}; failing tests' node logs are kept
# under runs/test-logs/ (test/conftest.py). Exit status 1 if any run failed.
set -euo pipefail
cd "$(dirname "$0")/.."
N=5
K=2
while getopts "n:k:" opt; do
  case $opt in
    n) N=$OPTARG ;;
    k) K=$OPTARG ;;
    *) echo "usage: $0 [-n N] [-k K] [TEST_FILE ...]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
FILES=("$@")
[ ${#FILES[@]} -gt 0 ] || FILES=(test/test_servo_driver_node.py test/test_learner_node.py
                                 test/test_clocks.py test/test_graph.py)
PY=${PYTHON:-.venv/bin/python}
OUT=runs/stress
rm -rf "$OUT"
mkdir -p "$OUT"

busy=()
stop_busy() { [ ${#busy[@]} -eq 0 ] || kill "${busy[@]}" 2>/dev/null || true; }
trap stop_busy EXIT
for _ in $(seq 1 "$K"); do
  "$PY" -c 'while True: pass' &
  busy+=($!)
done

echo "stress: ${#FILES[@]} files x $N runs under $K busy loops (load: $(cut -d' ' -f1-3 /proc/loadavg))"
status=0
for i in $(seq 1 "$N"); do
  start=$(date +%s)
  if "$PY" -m pytest -q -p no:cacheprovider "${FILES[@]}" --junitxml="$OUT/run$i.xml" \
      >"$OUT/run$i.log" 2>&1; then
    result=passed
  else
    result=FAILED
    status=1
  fi
  echo "run $i: $result in $(( $(date +%s) - start )) s ($(tail -n 1 "$OUT/run$i.log"))"
done
stop_busy
trap - EXIT

"$PY" - "$OUT" "$N" <<'EOF'
"""Failures per test over the runs' junit reports."""
import collections
import pathlib
import sys
import xml.etree.ElementTree as ET

out, n = pathlib.Path(sys.argv[1]), int(sys.argv[2])
fails, seen = collections.Counter(), set()
for report in sorted(out.glob('run*.xml')):
    for case in ET.parse(report).iter('testcase'):
        name = f"{case.get('classname')}::{case.get('name')}"
        seen.add(name)
        if case.find('failure') is not None or case.find('error') is not None:
            fails[name] += 1
print(f'{len(seen)} tests, {n} runs: {sum(fails.values())} failures')
print('| test | failed runs |')
print('|---|---|')
for name in sorted(seen):
    if fails[name]:
        print(f'| {name} | {fails[name]} of {n} |')
if not fails:
    print(f'| (every test) | 0 of {n} |')
EOF
exit $status
