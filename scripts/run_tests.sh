#!/usr/bin/env bash
# `make test`: every package's tests under colcon, then the integration tests in test/, then one
# table of totals. Exits non-zero on any failure or error, or if no test ran.
#
# Independent tests run at the same time (pytest-xdist): the package tests (CPU-bound) with
# TEST_JOBS workers per package, TEST_JOBS = the number of cores, at least 2; the integration
# tests not marked `serial` with INTEGRATION_JOBS workers, 2 x TEST_JOBS (they mostly wait on
# their node processes: about 0.2 CPU-s per second of wall time), each worker on a ROS domain of
# its own (test/conftest.py). The integration tests marked `serial` (stop deadlines, latency
# bounds, real-time rates, or processes that load the cores on purpose) run last, one at a time,
# with nothing else of the suite running. TEST_JOBS=1 runs every test one after the other.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
source scripts/env.sh
mkdir -p log results

cores=$(nproc)
jobs=${TEST_JOBS:-$((cores > 2 ? cores : 2))}
ijobs=${INTEGRATION_JOBS:-$((jobs > 1 ? 2 * jobs : 1))}
xdist=() xdist_pkg=()
# package tests: a file's tests stay on one worker (their module-scoped fixtures are costly)
((jobs > 1)) && xdist_pkg=(-n "$jobs" --dist loadfile)
((ijobs > 1)) && xdist=(-n "$ijobs" --dist worksteal)
began=$SECONDS
phase() { printf '== %s (%d s since the start) ==\n' "$1" $((SECONDS - began)); }

phase "colcon test (package tests, $jobs workers each)"
rm -rf build/*/pytest.xml build/integration*
colcon test --event-handlers console_direct- console_cohesion+ summary+ \
  --pytest-args -p no:cacheprovider "${xdist_pkg[@]}" > log/colcon-test.log 2>&1
colcon_rc=$?
grep -E '^(Starting|Finished|Failed|Summary)|failed|error' log/colcon-test.log | grep -v '^\s*$' | tail -30

integration() {   # integration NAME PYTEST-ARGS...: one pass over test/, its own JUnit file
  local name=$1; shift
  python -m pytest test -p no:cacheprovider -q --durations=20 \
    --junitxml="build/integration/pytest-$name.xml" -o junit_family=xunit1 "$@" \
    2>&1 | tee "log/integration-test-$name.log" | tail -40
  return "${PIPESTATUS[0]}"
}
phase "pytest test/ (integration tests, real processes; $ijobs workers)"
integration parallel -m 'not serial' "${xdist[@]}"
parallel_rc=$?
phase "pytest test/ -m serial (timing-sensitive integration tests, one at a time)"
integration serial -m serial
serial_rc=$?
phase "done"

python scripts/test_summary.py build
summary_rc=$?
ok() { [[ $1 -eq 0 || $1 -eq 5 ]]; }   # 5: pytest collected nothing in that pass
if [[ $colcon_rc -ne 0 || $summary_rc -ne 0 ]] || ! ok $parallel_rc || ! ok $serial_rc; then
  echo "make test: FAILED (colcon rc=$colcon_rc, integration rc=$parallel_rc parallel," \
       "$serial_rc serial; logs in log/)"
  exit 1
fi
echo "make test: all passed"
