# Two entry points for a fresh clone (Python >= 3.11): `make run` and `make test`.
export DVC_NO_ANALYTICS := 1
UV := $(shell command -v uv 2>/dev/null)
ifeq ($(UV),)
UV := python3 -m uv
endif

.PHONY: setup run recovery acceptance test test-fast bench

setup:
	@command -v uv >/dev/null 2>&1 || python3 -m uv --version >/dev/null 2>&1 || python3 -m pip install --quiet "uv==0.13.14"
	$(UV) sync --frozen

run: setup
	@git rev-parse --git-dir >/dev/null 2>&1 || git init -q
	$(UV) run dvc repro
	@echo "tables: runs/fixtures/<stage>/*.parquet   recordings: runs/fixtures/<stage>.rrd (mocap-ioc view DIR)"
	@echo "metrics: runs/fixtures/learn/learn_metrics.json runs/fixtures/evaluate/evaluate_metrics.json"
	$(UV) run dvc metrics show

recovery: setup
	$(UV) run mocap-ioc experiment recovery --out out/recovery

acceptance: run
	$(UV) run mocap-ioc experiment acceptance --out out/acceptance --params params.yaml

test: setup
	$(UV) run pytest -q

test-fast: setup
	$(UV) run pytest -q -m "not slow"

bench: setup
	for b in benchmarks/bench_*.py; do $(UV) run python $$b || exit 1; done
