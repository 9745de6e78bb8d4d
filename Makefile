# Set-up, build and test entry points. `make run` and `make test` do everything on a fresh machine
# with Python 3.11, a C++17 compiler and CMake; CUDA is used when nvcc is found. The workflow
# targets build the engine themselves (a Snakemake rule), so they depend only on `setup`.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
JOBS   ?= $(shell nproc 2>/dev/null || echo 2)
CULSM_CUDA ?= AUTO
CORES  ?= 2
CONFIG ?= config/config.yaml
CMAKE_FLAGS ?=

.PHONY: all setup engine engine-asan engine-tsan run paper sweep studies workflow-lint test test-engine test-slurm test-python test-corpus fuzz bench clean

all: engine

setup: $(VENV)/.installed

# Pinned versions: requirements/constraints.txt is what the tests ran with.
$(VENV)/.installed: pyproject.toml requirements/constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c requirements/constraints.txt -e ".[test]"
	touch $@

engine:
	cmake -S . -B build -DCULSM_CUDA=$(CULSM_CUDA) $(CMAKE_FLAGS)
	cmake --build build -j$(JOBS)

# The engine and its unit tests under AddressSanitizer and UBSan (CPU only).
engine-asan:
	cmake -S . -B build-asan -DCULSM_CUDA=OFF -DCULSM_SANITIZE=address,undefined -DCMAKE_BUILD_TYPE=RelWithDebInfo
	cmake --build build-asan -j$(JOBS)

# The threaded output path (writer threads, app/dump_pipeline.cpp) under ThreadSanitizer. OpenMP
# runs one thread there: libgomp's barriers are invisible to TSan and would be reported as races.
engine-tsan:
	cmake -S . -B build-tsan -DCULSM_CUDA=OFF -DCULSM_SANITIZE=thread -DCMAKE_BUILD_TYPE=RelWithDebInfo
	cmake --build build-tsan -j$(JOBS) --target culsm_tests

# The workflow targets resume: jobs an interrupted run left incomplete are rerun, finished ones
# are kept (Snakemake's lock still refuses a second run in the same folder).
SNAKEMAKE := $(BIN)/snakemake --cores $(CORES) --rerun-incomplete

run: setup
	$(SNAKEMAKE) --configfile $(CONFIG)

paper: setup
	$(SNAKEMAKE) --configfile config/paper.yaml

sweep: setup
	$(SNAKEMAKE) --configfile config/sweep.yaml

studies: setup
	$(SNAKEMAKE) studies --configfile config/studies.yaml

workflow-lint: setup
	$(BIN)/snakemake --lint

test: setup engine engine-asan engine-tsan test-engine test-corpus test-python

test-engine:
	ctest --test-dir build --output-on-failure -j$(JOBS)
	ASAN_OPTIONS=detect_leaks=1 ctest --test-dir build-asan --output-on-failure -j$(JOBS)
	OMP_NUM_THREADS=1 TSAN_OPTIONS=halt_on_error=1 ctest --test-dir build-tsan --output-on-failure -j$(JOBS) \
	  -R 'Dump|Ensemble|Determinism.SplitRun|Determinism.Restart|Breaking'

test-corpus:
	CULSM_BIN=build-asan/bin/culsm $(BIN)/pytest -q tests/culsm

test-python:
	CULSM_BIN=build/bin/culsm $(BIN)/pytest -q tests

# The Slurm profile against a real one-node Slurm on localhost (root; installs slurm and munge).
test-slurm: setup engine
	bash tests/slurm/run.sh

# Coverage-guided fuzzing of the parsers (clang + libFuzzer), FUZZ_SECONDS per target.
FUZZ_SECONDS ?= 30
fuzz:
	tests/fuzz/run.sh $(FUZZ_SECONDS)

bench: setup engine
	$(BIN)/python bench/bench_cpu.py

clean:
	rm -rf build build-asan build-tsan build-fuzz
