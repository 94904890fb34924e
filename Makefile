# The README's two commands: `make run` (the main job, `mrrt table1`) and `make test` (the test suite).
PY := .venv/bin/python

# The numerics-sensitive tests, run again by `make test-second-cpu` under another code path.
NUMERICS_TESTS := tests/torchmanifold tests/planners tests/robots/test_task_goals.py \
	tests/robots/test_table1.py::test_one_trial_reproduces_trial_0_of_the_readme_run
# A second CPU, simulated: the opt-out numerics with MKL's AVX2 branch and ATen's default kernels
# (torch at one thread, as pinned: the thread count is another axis than the CPU's code paths).
SECOND_CPU := MRRT_NUMERICS=native MKL_CBWR=AVX2 ATEN_CPU_CAPABILITY=default OMP_NUM_THREADS=1

.PHONY: run test test-slow test-second-cpu lint bench setup
setup:
	bash scripts/bootstrap.sh

run: setup
	$(PY) -m robots.experiments table1 $(ARGS)

# pytest runs in mrrt's numerics (pinned unless MRRT_NUMERICS=native): tests/conftest.py
test: setup
	$(PY) -m ruff check .
	$(PY) -m pytest -q --durations=25

test-second-cpu: setup
	$(SECOND_CPU) $(PY) -m pytest -q $(NUMERICS_TESTS)

test-slow: setup
	$(PY) -m pytest -q -m slow

bench: setup
	for b in benchmarks/bench_*.py; do $(PY) $$b || exit 1; done
