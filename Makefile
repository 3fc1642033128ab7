# The README's two commands: `make demo` and `make test`. Each builds its own virtual
# environment (.venv) from nothing, with the CPU build of torch pinned explicitly, so a fresh
# machine needs only Python 3.11+ and make.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# The CPU build of torch, named exactly; a bare `torch` would pull a multi-GB CUDA build. Then
	# handsdk with every extra (learn, gym, viz, scale: pyproject.toml) and the test tools. A robot
	# PC needs only `pip install handsdk` (no torch).
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e '.[all,test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/handsdk demo --out out/demo

test: $(STAMP)
	$(PY) -m pytest -q

# Static checks (CI runs them beside the tests): ruff's rules and mypy strict, as configured in
# pyproject.toml.
lint: $(STAMP)
	$(VENV)/bin/ruff check handsdk tests benchmarks examples scripts
	$(VENV)/bin/mypy handsdk

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) out
