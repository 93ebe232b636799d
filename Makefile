# The two commands a user needs: `make demo` and `make test`. Both create .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench soak lint clean browser mutants

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/roboinfant bringup -o runs/demo

# two workers, a test file each at a time (a file's tests share their module fixtures and, for
# the network namespaces, their addresses); then, by themselves, the tests marked `alone`; and
# /dev/shm: what exited processes left freed, and nothing a leftover process holds
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m tests.shm_left --save .shm-before.json
	$(BIN)/python -m pytest -q -n 2 --dist loadfile -m "not alone" tests
	$(BIN)/python -m pytest -q -m alone tests
	$(BIN)/python -m tests.shm_left --since .shm-before.json

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[bench]' || echo "bench: dora-rs could not be installed; its lines will be skipped"
	$(BIN)/python benchmarks/run_all.py

# Deliberate bugs in the robot's promises, one at a time, against the tests named for each
# (tests/mutants/mutants.toml); prints MUTANTS caught=N/M. Not part of `make test`.
mutants: $(STAMP)
	$(BIN)/python tests/mutants/run.py

# Ten minutes of realtime childhood with recording: losses, memory, latency, restarts.
soak: $(STAMP)
	$(BIN)/python -m benchmarks.soak --minutes 10

# Debian's Chromium for the report's browser check (root, apt); without it that check skips.
browser:
	command -v chromium >/dev/null || (apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null)

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) build *.egg-info
