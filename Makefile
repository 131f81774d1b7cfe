# The commands of the README. Each runs the set-up first (fast when done).
# test-fast: the pure-Python tests, with the solvers hidden (see tests/conftest.py): no LIGGGHTS,
# OpenFOAM or MPI, and not the few slow ones; test runs everything (CI).
.PHONY: run test test-fast setup

setup:
	@scripts/setup.sh

run: setup
	.venv/bin/sandstorm run cases/quickstart

test: setup
	.venv/bin/python -m pytest -q

test-fast: setup
	.venv/bin/python -m pytest -q -m "not solver and not slow" --without-solvers
