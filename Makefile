# Two set-up commands for a fresh machine (Python 3.11+ and make): `make demo`, `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
DEMO_OUT ?= demo-out

.PHONY: demo test lint bench validation fuzz fuzz-atheris clean clean-venv distclean sitl

# The venv, once (pip stays quiet but for warnings; these lines say what it is doing).
$(STAMP): pyproject.toml
	@echo "make: [1/3] creating the virtual environment $(VENV) with $(PYTHON)"
	$(PYTHON) -m venv $(VENV)
	@echo "make: [2/3] upgrading pip in $(VENV)"
	$(BIN)/python -m pip install --quiet --upgrade pip
	@echo "make: [3/3] installing ada-ground and its dependencies (numpy, scipy, numba, pandas,"
	@echo "      pyarrow, pymavlink, rerun-sdk, matplotlib; for the tests pytest, MAVProxy ...):"
	@echo "      about 2.5 GB, a few minutes the first time; pip prints only warnings and errors"
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)
	@echo "make: $(VENV) is ready (the commands are in $(BIN); no need to activate it)"

# A second `make demo` replaces the first: the new demo is built beside $(DEMO_OUT) and
# swapped in only once complete.
demo: $(STAMP)
	$(BIN)/ada-ground demo --out $(DEMO_OUT) --overwrite

# One pytest worker per core, at most 4: many tests wait on simulated links in real time
# (measured 16 Dec 2026, 2 workers on 2 cores: 832 tests in 7.8 minutes).
test: $(STAMP)
	$(BIN)/ruff check ada_ground analysis firmware_protocol tests bench
	$(BIN)/python -m pytest -q -p no:cacheprovider -n auto --maxprocesses 4

lint: $(STAMP)
	$(BIN)/ruff check ada_ground analysis firmware_protocol tests bench

bench: $(STAMP)
	for f in bench/bench_*.py; do $(BIN)/python $$f || exit 1; done

# Output only; the venv stays (clean-venv removes it, distclean both).
clean:
	rm -rf $(DEMO_OUT) $(DEMO_OUT).partial-* $(DEMO_OUT).old-*

clean-venv:
	rm -rf $(VENV)

distclean: clean clean-venv

# The SITL firmware library (built on first use anyway; cached by a hash of its sources).
sitl: $(STAMP)
	$(BIN)/python -c "from ada_ground.sitl.build import library_path; print(library_path())"

validation: $(STAMP)
	$(BIN)/ada-ground sim validate --out docs/validation.md --analysis-doc docs/analysis.md

# The long fuzz run: 10^5 inputs per decoder (about 22 minutes on 2 cores), then 10^6 inputs
# per firmware libFuzzer target under ASan + UBSan, both at once (about 40 minutes on 2
# quiet cores, an hour on loaded ones);
# exit 1 on a new finding (docs/reliability.md has the figures).
fuzz: $(STAMP)
	$(BIN)/python bench/fuzz.py --inputs 100000 --jobs 2
	$(BIN)/python -m ada_ground.sitl.fuzzbuild --runs 1000000 --jobs 2

fuzz-atheris: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[fuzz]'
	$(BIN)/python bench/fuzz.py --engine atheris --inputs 100000 --jobs 2
