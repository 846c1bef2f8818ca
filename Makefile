# Set-up and everyday commands. Both `demo` and `test` work on a fresh clone.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
export PYOPENGL_PLATFORM ?= egl

.PHONY: venv demo test bench lint clean

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)

venv: $(BIN)/activate
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[dev,gui]"

demo: venv
	$(BIN)/sheetanim demo --out out/demo

test: venv
	$(BIN)/python -m pytest -q

bench: venv
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

lint: venv
	$(BIN)/ruff check sheetanim gui tests benchmarks

clean:
	rm -rf $(VENV) out
