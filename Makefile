# waco — every target sets itself up (.venv with pinned dependencies, system libraries).
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: setup demo test lint bench lock clean

setup:
	@sh scripts/bootstrap.sh

demo: setup
	@$(BIN)/waco demo --out $(OUT)/demo --json $(OUT)/demo/summary.json

test: setup
	@$(BIN)/ruff check waco_tools controller_loop tests benchmarks
	@$(BIN)/ruff format --check waco_tools controller_loop tests benchmarks
	@$(BIN)/mypy
	@$(BIN)/python -m pytest -q

bench: setup
	@$(BIN)/python -m benchmarks.run --out BENCHMARKS.md

lock:
	rm -rf /tmp/waco-lock && python3 -m venv /tmp/waco-lock
	/tmp/waco-lock/bin/pip install -q ".[dev]"
	(echo "# Exact versions of every dependency, direct and transitive (pip freeze of .[dev])."; \
	 echo "# Regenerate: make lock"; \
	 /tmp/waco-lock/bin/pip freeze --all --exclude waco | grep -v '^pip==' | grep -v '^-e') > requirements.lock

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .mypy_cache .ruff_cache
