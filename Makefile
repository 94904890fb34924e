# The README's two commands: `make run` (the main job, `mrrt table1`) and `make test` (the test suite).
PY := .venv/bin/python

.PHONY: run test test-slow lint bench setup
setup:
	bash scripts/bootstrap.sh

run: setup
	$(PY) -m robots.experiments table1 $(ARGS)

test: setup
	$(PY) -m ruff check .
	$(PY) -m pytest -q

test-slow: setup
	$(PY) -m pytest -q -m slow

bench: setup
	for b in benchmarks/bench_*.py; do $(PY) $$b || exit 1; done
