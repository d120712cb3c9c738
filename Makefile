# Everything a newcomer needs: `make reproduce` and `make test` bootstrap .venv themselves.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: reproduce test bench trims mutants clean

$(STAMP): pyproject.toml requirements.lock
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "wingbeat needs Python >= 3.11")'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.lock
	@# offline first, with the venv's own setuptools; an old one (Python 3.11's: no editable wheels without
	@# `wheel`) fails quietly, and the build-isolated install that follows says what goes wrong, if anything
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e . > /dev/null 2>&1 || \
		$(BIN)/python -m pip install --quiet --no-deps -e .
	touch $(STAMP)

reproduce: $(STAMP)
	$(BIN)/wingbeat reproduce --out results

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadgroup -q

bench: $(STAMP)
	$(BIN)/python bench/run.py

# the default preset's hover trim, shipped in wingbeat/presets; tests/test_flight.py checks it against the code
trims: $(STAMP)
	$(BIN)/python -c 'from wingbeat.sim.trim import write_shipped_trims; write_shipped_trims()'

# a mutation trial of the tests (not part of CI): one-line physics bugs, each must make its tests fail
mutants: $(STAMP)
	$(BIN)/python tools/mutants.py

clean:
	rm -rf $(VENV) results
