# mobmanip_planner: `make demo`, `make test`, `make bench`; each creates .venv first if needed.
PYTHON ?= python3
VENV   := .venv
VPY    := $(VENV)/bin/python
STAMP  := $(VENV)/.mobmanip-installed

.PHONY: venv demo test lint bench clean

venv: $(STAMP)

# The stamp is newer than everything it was built from, so a second `make venv` does nothing.
$(STAMP): requirements.txt requirements-nodeps.txt setup.py setup.cfg package.xml ruff.toml
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -r requirements.txt
	$(VPY) -m pip install --no-deps -r requirements-nodeps.txt
	$(VPY) -m pip install --no-deps --no-build-isolation --use-pep517 -e .
	touch $@

demo: venv
	mkdir -p out/demo
	$(VENV)/bin/mobmanip-run --case sim2 --bag out/demo/sim2.mcap --summary-json out/demo/sim2_summary.json
	$(VENV)/bin/mobmanip-plot out/demo/sim2.mcap --out out/demo
	@echo "demo output (recording, summary, figures): out/demo/"

test: venv lint
	$(VPY) -m pytest -q test

lint: venv
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

bench: venv
	$(VPY) -m mobmanip_planner.bench

clean:
	rm -rf $(VENV) build *.egg-info out
