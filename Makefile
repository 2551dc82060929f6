PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Every package's exact version, as tested (make lock refreshes it; README: Locked installs)
LOCK := requirements.lock

.PHONY: run test bench lock clean chromium firmware avr-tools firmware-for-tests bench-hardware

$(BIN)/python:
	$(PY) -m venv $(VENV)

# pip itself comes from the lock too; -c pins every package, direct or not, to its line
$(STAMP): $(BIN)/python pyproject.toml $(LOCK)
	$(BIN)/python -m pip install --quiet -c $(LOCK) pip
	$(BIN)/python -m pip install --quiet -c $(LOCK) -e ".[test]"
	$(BIN)/python -m pip check
	touch $(STAMP)

# A fresh virtual environment in a temporary folder gets the newest releases that
# pyproject.toml allows (test and dev extras); their versions become the lock.
lock:
	@set -e; tmp=$$(mktemp -d); trap 'rm -rf "$$tmp"' EXIT; \
	$(PY) -m venv "$$tmp/venv"; \
	"$$tmp/venv/bin/python" -m pip install --quiet --upgrade pip; \
	"$$tmp/venv/bin/python" -m pip install --quiet -e ".[test,dev]"; \
	{ echo "# The versions make run and make test install (pip install -c $(LOCK)):"; \
	  echo "# made by 'make lock' with Python $$("$$tmp/venv/bin/python" -c \
	    'import platform; print(platform.python_version())') on $$(uname -sm). Do not edit."; \
	  "$$tmp/venv/bin/python" -m pip freeze --all --exclude-editable; } > $(LOCK).tmp; \
	mv $(LOCK).tmp $(LOCK); echo "wrote $(LOCK): $$(grep -c '==' $(LOCK)) packages"

run: $(STAMP)
	$(BIN)/crplan reproduce --out results

# The suite spread over the machine's cores (pytest-xdist), a test file to a worker: a
# file's module fixtures are built once; the files that share the whole-body kernel go to
# one worker together (tests/conftest.py: KERNEL_GROUPS). TEST_WORKERS=0 runs it in this
# one process.
TEST_WORKERS ?= auto
test: $(STAMP) chromium firmware-for-tests
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder

# The browser tests drive Debian's chromium (no browser download at run time).
chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing Debian's chromium for the browser tests"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium \
	    >/dev/null; }

# The firmware (firmware/: avr-gcc, avr-libc) and its simavr harness (simavr, libsimavr-dev).
firmware: avr-tools
	$(MAKE) -C firmware all harness

avr-tools:
	@command -v avr-gcc >/dev/null 2>&1 && test -f /usr/include/simavr/sim_avr.h || { \
	  echo "installing Debian's gcc-avr, avr-libc, simavr, libsimavr-dev for the firmware"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gcc-avr \
	    avr-libc simavr libsimavr-dev >/dev/null; }

# The firmware tests run where it builds; elsewhere they are skipped, saying why.
firmware-for-tests:
	@$(MAKE) --no-print-directory firmware >/dev/null 2>&1 || \
	  echo "firmware not built (no avr-gcc/simavr here): its tests will be skipped"

bench-hardware: $(STAMP) firmware
	$(BIN)/python -m crplan.hardware.bench || echo "hardware benchmarks skipped: the firmware did not build here"

bench: $(STAMP) firmware-for-tests
	$(BIN)/python benchmarks/run.py
	$(BIN)/python benchmarks/ga_speed.py --out results/bench/ga_speed.json
	$(BIN)/python -m crplan.hardware.bench || echo "hardware benchmarks skipped: the firmware did not build here"
	$(BIN)/python studies/bench_scaling.py --out results/bench/study_scaling

clean:
	rm -rf $(VENV) results build *.egg-info firmware/build
