# Fresh machine (Python 3.11, nothing else):  make demo   |   make test
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-$(shell cat requirements.txt setup.py | cksum | cut -d' ' -f1)

.PHONY: venv demo bags evaluate test bench fig11 romano clean clean-numba

$(STAMP): requirements.txt setup.py
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade "pip>=23.2" >/dev/null
	$(BIN)/python -m pip install -q -r requirements.txt
	$(BIN)/python -m pip install -q --no-deps -e .
	$(BIN)/python -m lugre_estimator.warmup
	rm -f $(VENV)/.installed-*; touch $@

venv: $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/lugre-replay bags/brake_wet.mcap --params config/mid_size_car.yaml \
	    --output out/brake_wet_estimates.mcap --plot out/brake_wet_report.png
	@echo "wrote out/brake_wet_estimates.mcap and out/brake_wet_report.png"

bags: $(STAMP)
	$(BIN)/python -m lugre_estimator.make_bags --out bags

evaluate: $(STAMP)
	$(BIN)/python -m lugre_estimator.evaluate

# The suite on every core, one test file per worker (a file's cached simulations are
# computed once; the DDS tests of test_node.py stay on one worker): 4-11 min on two cores,
# 15 serially.
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --dist loadfile test

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_tyre.py

fig11: $(STAMP)
	$(BIN)/python examples/fig11_braking.py --output docs/fig11.png

romano: $(STAMP)
	$(BIN)/python examples/romano_fig1.py --output docs/romano_fig1.png
	$(BIN)/python examples/romano_transients.py --output docs/romano_transients.png
	$(BIN)/python examples/romano_tight_turn.py --markdown
	$(BIN)/python benchmarks/bench_romano.py

# numba's on-disk cache is checked against each function's own file only; lugre_estimator
# drops it on import when a kernel module changed (_jit.py). By hand:
clean-numba:
	find . -path ./$(VENV) -prune -o \( -name '*.nbi' -o -name '*.nbc' \) -print0 | xargs -0 rm -f

clean: clean-numba
	rm -rf $(VENV) out .pytest_cache
