#!/usr/bin/env bash
# `make test`: every package's tests under colcon, then the integration tests in test/,
# then one table of totals. Exits non-zero on any failure or error, or if no test ran.
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
source scripts/env.sh
mkdir -p log results

echo "== colcon test (package tests) =="
rm -rf build/*/pytest.xml
colcon test --event-handlers console_direct- console_cohesion+ summary+ \
  --pytest-args -p no:cacheprovider > log/colcon-test.log 2>&1
colcon_rc=$?
grep -E '^(Starting|Finished|Failed|Summary)|failed|error' log/colcon-test.log | grep -v '^\s*$' | tail -30

echo "== pytest test/ (integration tests, real processes) =="
python -m pytest test -p no:cacheprovider -q --junitxml=build/integration/pytest.xml -o junit_family=xunit1 \
  2>&1 | tee log/integration-test.log | tail -40
integration_rc=${PIPESTATUS[0]}

python scripts/test_summary.py build
summary_rc=$?
if [[ $colcon_rc -ne 0 || $summary_rc -ne 0 ]] || [[ $integration_rc -ne 0 && $integration_rc -ne 5 ]]; then
  echo "make test: FAILED (colcon rc=$colcon_rc, integration rc=$integration_rc; logs in log/)"
  exit 1
fi
echo "make test: all passed"
