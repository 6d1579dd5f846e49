# The project's commands. `make demo` and `make test` set everything up on their own.
SHELL := /bin/bash
.PHONY: setup build demo test bench robustness hil fil docs-tables clean

setup:
	@bash scripts/bootstrap.sh

build: setup

demo: setup
	@source scripts/env.sh && python -m quad_experiments.demo

test: setup
	@bash scripts/run_tests.sh

bench: setup
	@source scripts/env.sh && python benchmarks/run_all.py

robustness: setup
	@source scripts/env.sh && python -m quad_experiments.robustness

# Rerun every command whose tables docs/ shows (after a re-tune: one command; issue 22 item 5).
docs-tables: setup
	@source scripts/env.sh && python -m quad_experiments.doc_tables

clean:
	rm -rf build install log results

hil: setup
	@source scripts/env.sh && python -m quad_experiments.hil --path hil

fil: setup
	@source scripts/env.sh && python -m quad_experiments.hil --path fil
