# The two commands of the README. Each runs the set-up first (fast when done).
.PHONY: run test setup

setup:
	@scripts/setup.sh

run: setup
	.venv/bin/sandstorm run cases/quickstart

test: setup
	.venv/bin/python -m pytest -q
