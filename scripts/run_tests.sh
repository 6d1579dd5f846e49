#!/usr/bin/env bash
# `make test`: every package's tests under colcon, then the integration tests in test/, then one
# table of totals. Exits non-zero on any failure or error, or if no test ran.
#
# Independent tests run at the same time (docs/testing.md):
# 1. the package tests (colcon, two packages at a time, one per core; CPU-bound) run in the
#    background (at nice PACKAGE_NICE, default 0) beside the integration tests' parallel pass:
#    the integration tests not marked `serial` or `wallclock`, on INTEGRATION_JOBS pytest-xdist
#    workers (default 2 x the cores, at least 4: they mostly wait on their node processes, about
#    0.2 CPU-s per second of wall time), each worker on a ROS domain of its own
#    (test/conftest.py). The package tests take the CPU the integration tests leave idle (nice
#    10 starved them behind other jobs' load: 16.7 min for a package of 55 s).
# 2. when both are done, the wall-clock pass: the tests marked `wallclock` (nodes on the wall
#    clock with generous bounds: fail-safes, playback, discovery) on WALLCLOCK_JOBS workers
#    (default 2), beside each other only, nothing CPU-heavy running.
# 3. last, the serial pass: the tests marked `serial` (strict time bounds: stop deadlines,
#    latency percentiles, real-time rates, or busy processes started on purpose), one at a time,
#    nothing else of the suite running. A test marked both runs here.
# PACKAGE_JOBS=N gives each package's pytest N xdist workers too (default 1: the package tests
# are CPU-bound, and workers compiled the same test kernels at once). INTEGRATION_JOBS=1 runs
# everything one after the other: the package tests, then every integration test, one at a time.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
source scripts/env.sh
mkdir -p log results

cores=$(nproc)
pjobs=${PACKAGE_JOBS:-1}
ijobs=${INTEGRATION_JOBS:-$((cores > 2 ? 2 * cores : 4))}
wjobs=${WALLCLOCK_JOBS:-2}
((ijobs > 1)) || wjobs=1
pnice=${PACKAGE_NICE:-0}
xdist=() xdist_wall=() xdist_pkg=()
# package tests: a file's tests stay on one worker (their module-scoped fixtures are costly)
((pjobs > 1)) && xdist_pkg=(-n "$pjobs" --dist loadfile)
# integration tests: each worker takes the next test (longest first, test/conftest.py
# START_FIRST) when it has fewer than two queued
((ijobs > 1)) && xdist=(-n "$ijobs" --dist load --maxschedchunk 1)
((wjobs > 1)) && xdist_wall=(-n "$wjobs" --dist load --maxschedchunk 1)
began=$SECONDS
phase() { printf '== %s (%d s since the start) ==\n' "$*" $((SECONDS - began)); }

package_tests() {   # package_tests [PREFIX...]: e.g. nice -n 10
  "$@" colcon test --event-handlers console_direct- console_cohesion+ summary+ \
    --pytest-args -p no:cacheprovider "${xdist_pkg[@]}" > log/colcon-test.log 2>&1
}
package_summary() {
  grep -E '^(Starting|Finished|Failed|Summary)|failed|error' log/colcon-test.log | grep -v '^\s*$' \
    | tail -30
}
integration() {   # integration NAME PYTEST-ARGS...: one pass over test/, its own JUnit file
  local name=$1; shift
  python -m pytest test -p no:cacheprovider -q --durations=20 \
    --junitxml="build/integration/pytest-$name.xml" -o junit_family=xunit1 "$@" \
    2>&1 | tee "log/integration-test-$name.log" | tail -40
  return "${PIPESTATUS[0]}"
}

rm -rf build/*/pytest.xml build/integration*
if ((ijobs > 1)); then
  phase "colcon test (package tests, nice $pnice, in the background) and pytest test/ (integration" \
        "tests, parallel pass; $ijobs workers)"
  (
    package_tests nice -n "$pnice"
    rc=$?
    phase "colcon test done (rc=$rc)"
    exit $rc
  ) &
  colcon_pid=$!
  integration parallel -m 'not serial and not wallclock' "${xdist[@]}"
  parallel_rc=$?
  phase "parallel pass done; waiting for the package tests"
  wait "$colcon_pid"
  colcon_rc=$?
  package_summary
else
  phase "colcon test (package tests, $pjobs pytest worker(s) per package)"
  package_tests
  colcon_rc=$?
  package_summary
  phase "pytest test/ (integration tests, parallel pass; 1 worker)"
  integration parallel -m 'not serial and not wallclock'
  parallel_rc=$?
fi
phase "pytest test/ -m wallclock (wall-clock integration tests, $wjobs at a time)"
integration wallclock -m 'wallclock and not serial' "${xdist_wall[@]}"
wallclock_rc=$?
phase "pytest test/ -m serial (timing-sensitive integration tests, one at a time)"
integration serial -m serial
serial_rc=$?
phase "done"

python scripts/test_summary.py build
summary_rc=$?
ok() { [[ $1 -eq 0 || $1 -eq 5 ]]; }   # 5: pytest collected nothing in that pass
if [[ $colcon_rc -ne 0 || $summary_rc -ne 0 ]] || ! ok $parallel_rc || ! ok $wallclock_rc \
    || ! ok $serial_rc; then
  echo "make test: FAILED (colcon rc=$colcon_rc, integration rc=$parallel_rc parallel," \
       "$wallclock_rc wallclock, $serial_rc serial; logs in log/)"
  exit 1
fi
echo "make test: all passed"
