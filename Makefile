# Two entry points for a fresh clone (Python >= 3.11): `make run` and `make test`.
export DVC_NO_ANALYTICS := 1
UV := $(shell command -v uv 2>/dev/null)
ifeq ($(UV),)
UV := python3 -m uv
endif

.PHONY: setup run recovery acceptance lint test test-fast bench

setup: .venv/.synced

# Installs again only when the lock changed (or on a fresh clone). --compile-bytecode: the libraries'
# byte code is compiled once, here, not by every command that imports them (with PYTHONDONTWRITEBYTECODE
# set, as on CI, it would never be cached, and each start of dvc or mocap-ioc would compile numba anew).
.venv/.synced: uv.lock pyproject.toml
	@command -v uv >/dev/null 2>&1 || python3 -m uv --version >/dev/null 2>&1 || python3 -m pip install --quiet "uv==0.13.14"
	$(UV) sync --frozen --compile-bytecode
	@touch $@

run: setup
	@git rev-parse --git-dir >/dev/null 2>&1 || git init -q
	$(UV) run --frozen dvc repro
	@$(UV) run --frozen mocap-ioc report runs/fixtures

lint: setup
	$(UV) run --frozen ruff check pipeline tests benchmarks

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
