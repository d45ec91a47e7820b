# Fresh machine (Python 3.11, nothing else):  make demo   |   make test
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-$(shell cat requirements.txt setup.py | cksum | cut -d' ' -f1)

.PHONY: venv demo test bench fig11 clean

$(STAMP): requirements.txt setup.py
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade "pip>=23.2" >/dev/null
	$(BIN)/python -m pip install -q -r requirements.txt
	$(BIN)/python -m pip install -q --no-deps -e .
	rm -f $(VENV)/.installed-*; touch $@

venv: $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/lugre-curves --speed 16.67 --fz 2000 --sweep slip --from -1 --to 0 --points 101 \
	    --csv out/braking_curve.csv --plot out/braking_curve.png
	@echo "wrote out/braking_curve.csv and out/braking_curve.png"

test: $(STAMP)
	$(BIN)/python -m pytest -q test

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_tyre.py

fig11: $(STAMP)
	$(BIN)/python examples/fig11_braking.py --output docs/fig11.png

clean:
	rm -rf $(VENV) out .pytest_cache
