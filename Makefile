# Two entry points for a fresh clone (Python >= 3.11): `make run` and `make test`.
export DVC_NO_ANALYTICS := 1
UV := $(shell command -v uv 2>/dev/null)
ifeq ($(UV),)
UV := python3 -m uv
endif

.PHONY: setup run recovery acceptance lint test test-fast bench real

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
	$(UV) run --frozen ruff format --check pipeline tests benchmarks
	$(UV) run --frozen mypy

recovery: setup
	$(UV) run mocap-ioc experiment recovery --out out/recovery

acceptance: run
	$(UV) run mocap-ioc experiment acceptance --out out/acceptance --params params.yaml

test: setup
	$(UV) run pytest -q -n 2 --dist loadfile

test-fast: setup
	$(UV) run pytest -q -n 2 --dist loadfile -m "not slow"

bench: setup
	for b in benchmarks/bench_*.py; do $(UV) run python $$b || exit 1; done

# Leave-one-person-out on the real UE ADL set (README "Real people: leave-one-person-out"). Each step's output
# is a file target under out/real/, so a rerun after a change to learn or evaluate repeats only `people`.
REAL_DATA ?= ../shared/data/real/ue_adl_reaching
REAL := out/real
REAL_PEOPLE := ADL001 ADL002 ADL003

real: $(REAL)/people/people_summary.csv

$(REAL)/logs/.done:
	@mkdir -p $(REAL)
	for p in $(REAL_PEOPLE); do \
	  $(UV) run mocap-ioc import $(REAL_DATA)/$$p -o $(REAL)/logs --up z --participants $(REAL_DATA)/participants.csv \
	    > $(REAL)/import_$$p.log || exit 1; done
	touch $@

$(REAL)/ingest/markers.parquet: $(REAL)/logs/.done
	$(UV) run mocap-ioc ingest $(REAL)/logs/*.mcap -o $(REAL)/ingest --quiet

$(REAL)/retarget/joints.parquet: $(REAL)/ingest/markers.parquet
	$(UV) run mocap-ioc retarget $(REAL)/ingest -o $(REAL)/retarget --quiet

$(REAL)/segment/demos.parquet: $(REAL)/retarget/joints.parquet
	$(UV) run mocap-ioc segment $(REAL)/retarget --markers $(REAL)/ingest/markers.parquet -o $(REAL)/segment \
	  --set speed_marker=RFTP --set relative_threshold=0.02 --set cutoff_hz=10

$(REAL)/sample/features.parquet: $(REAL)/segment/demos.parquet
	$(UV) run mocap-ioc sample $(REAL)/segment -o $(REAL)/sample

$(REAL)/people/people_summary.csv: $(REAL)/sample/features.parquet $(wildcard pipeline/ioc/*.py pipeline/planning/*.py pipeline/evaluation/*.py)
	$(UV) run mocap-ioc experiment people $(REAL)/segment $(REAL)/sample --out $(REAL)/people --params params.yaml
