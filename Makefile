PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test bench clean chromium firmware avr-tools firmware-for-tests bench-hardware

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/crplan reproduce --out results

test: $(STAMP) chromium firmware-for-tests
	$(BIN)/python -m pytest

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
