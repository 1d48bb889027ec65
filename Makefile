# Two set-up commands for a fresh machine (Python 3.11+ and make): `make demo`, `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
DEMO_OUT ?= demo-out

.PHONY: demo test lint bench validation fuzz fuzz-atheris clean sitl

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/ada-ground demo --out $(DEMO_OUT)

test: $(STAMP)
	$(BIN)/ruff check ada_ground analysis firmware_protocol tests bench
	$(BIN)/python -m pytest -q -p no:cacheprovider

lint: $(STAMP)
	$(BIN)/ruff check ada_ground analysis firmware_protocol tests bench

bench: $(STAMP)
	for f in bench/bench_*.py; do $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) $(DEMO_OUT)

# The SITL firmware library (built on first use anyway; cached by a hash of its sources).
sitl: $(STAMP)
	$(BIN)/python -c "from ada_ground.sitl.build import library_path; print(library_path())"

validation: $(STAMP)
	$(BIN)/ada-ground sim validate --out docs/validation.md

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
