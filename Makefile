# The front door. `make demo` and `make test` each bootstrap (fast when nothing is missing),
# configure, build, and then do their job. See README.md.
PRESET ?= ci
BUILD_DIR := build/$(PRESET)
DEMO_PORT ?= 8080
DEMO_BOTS ?= 6
# Node.js from .venv when the machine's is too old for the web client (scripts/bootstrap decides).
export PATH := $(CURDIR)/.venv/node/bin:$(PATH)

.PHONY: all bootstrap configure build test demo format check-format dev asan release bench clean help

all: build

help:
	@echo "make demo      start embody-server with $(DEMO_BOTS) demo bots and print the viewer URL"
	@echo "make test      run every test suite (C++ via ctest, web, Python, conformance, checks);"
	@echo "               SKIP=\"e2e fuzz-smoke\" make test skips suites by name (the summary says so)"
	@echo "make build     bootstrap, configure and build the '$(PRESET)' preset (PRESET=dev|asan|release|ci)"
	@echo "make bench     build the release preset and run the solver benchmark"
	@echo "make format    apply .clang-format to every C++ file"

# The capability checks (each test tool run once) matter only when tests run.
BOOTSTRAP_FLAGS := $(if $(filter test dev asan release,$(MAKECMDGOALS)),,--no-checks)

bootstrap:
	@scripts/bootstrap $(BOOTSTRAP_FLAGS)

configure: bootstrap
	@mkdir -p build && cmake --preset $(PRESET) > $(BUILD_DIR).configure.log 2>&1 || (cat $(BUILD_DIR).configure.log; exit 1)
	@grep -E 'EMBODY_|Embody' $(BUILD_DIR).configure.log || true

build: configure
	@cmake --build --preset $(PRESET)

test: build
	@scripts/run-tests $(BUILD_DIR)

demo: build
	@scripts/demo $(BUILD_DIR) $(DEMO_PORT) $(DEMO_BOTS)

bench:
	@$(MAKE) --no-print-directory build PRESET=release
	@build/release/bench/embody_core_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

dev asan release:
	@$(MAKE) --no-print-directory test PRESET=$@

format:
	@scripts/check-format --fix

check-format:
	@scripts/check-format

clean:
	rm -rf build
