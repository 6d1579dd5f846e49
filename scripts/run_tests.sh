#!/usr/bin/env bash
# `make test`: every package's tests under colcon, then the integration tests in test/, then one
# table of totals. Exits non-zero on any failure or error, or if no test ran.
#
# Independent tests run at the same time: the package tests PACKAGE_LANES packages at a time
# (default: the cores), the longest first; the integration tests not marked `serial` run on
# INTEGRATION_JOBS pytest-xdist workers (default 2 x the cores, at least 4: they mostly wait on
# their node processes, about 0.2 CPU-s per second of wall time), each worker on a ROS domain of
# its own (test/conftest.py).
# The integration tests marked `serial` (stop deadlines, latency bounds, real-time rates, or
# processes that load the cores on purpose) run last, one at a time, with nothing else of the
# suite running. PACKAGE_JOBS=N gives each package's pytest N xdist workers too (default 1:
# the package tests are CPU-bound, and workers compiled the same test kernels at once).
# INTEGRATION_JOBS=1 runs the integration tests one after the other, as before.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
source scripts/env.sh
mkdir -p log results

cores=$(nproc)
pjobs=${PACKAGE_JOBS:-1}
ijobs=${INTEGRATION_JOBS:-$((cores > 2 ? 2 * cores : 4))}
xdist=() xdist_pkg=()
# package tests: a file's tests stay on one worker (their module-scoped fixtures are costly)
((pjobs > 1)) && xdist_pkg=(-n "$pjobs" --dist loadfile)
((ijobs > 1)) && xdist=(-n "$ijobs" --dist worksteal)
began=$SECONDS
phase() { printf '== %s (%d s since the start) ==\n' "$1" $((SECONDS - began)); }

# Package tests: one `colcon test --packages-select P` per package, PACKAGE_LANES at a time
# (default: the cores), the longest first (LONGEST_FIRST, measured; others after them). A test
# of a package does not wait for its dependencies' tests (one colcon run orders them by the
# dependency graph: quad_attitude_control's 52 s, then quad_tuning's 148 s, then
# quad_identification's, one after the other while the other core idled; 275 s in cc20).
LONGEST_FIRST=(quad_tuning quad_identification quad_experiments quad_attitude_control
               quad_serial_bridge ros2cli_lite quad_plant_sim quad_logging quad_scenarios)
lanes=${PACKAGE_LANES:-$cores}
package_test() {   # package_test PKG: its colcon test, its own log base; exit status of colcon
  # shellcheck disable=SC2086  # PKG_XDIST: words of pytest arguments, split on purpose
  colcon --log-base "log/colcon/$1" test --packages-select "$1" \
    --event-handlers console_direct- console_cohesion+ summary+ \
    --pytest-args -p no:cacheprovider $PKG_XDIST > "log/colcon/$1.log" 2>&1
}
export -f package_test
export PKG_XDIST="${xdist_pkg[*]}"
phase "colcon test (package tests, $lanes packages at a time, $pjobs pytest worker(s) each)"
rm -rf build/*/pytest.xml build/integration* log/colcon log/colcon-test.log
mkdir -p log/colcon
mapfile -t all_packages < <(colcon list --names-only 2>/dev/null)
ordered=()
for p in "${LONGEST_FIRST[@]}" "${all_packages[@]}"; do
  [[ " ${all_packages[*]} " == *" $p "* && " ${ordered[*]} " != *" $p "* ]] && ordered+=("$p")
done
# xargs hands the next package to whichever lane is free; its status is 123 if any run failed
printf '%s\n' "${ordered[@]}" | xargs -P "$lanes" -I{} bash -c 'package_test "$1"; rc=$?; echo "package $1: rc=$rc"; exit $rc' _ {} \
  > log/colcon-lanes.log 2>&1
colcon_rc=$?
for p in "${ordered[@]}"; do cat "log/colcon/$p.log"; done > log/colcon-test.log
cat log/colcon-lanes.log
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
