# Splatcast quick start. `make run` and `make test` are the two commands of the README; both set up
# everything they need first (Debian packages via deploy/install-deps.sh, then CMake presets).
SHELL := /bin/bash
JOBS ?= $(shell nproc)
DEMO_DIR ?= build/demo

.PHONY: run test deps configure build build-asan test-release test-asan bench clean

deps:
	@bash deploy/install-deps.sh

configure: deps
	@cmake --preset release > build-configure.log 2>&1 || { cat build-configure.log; exit 1; }
	@rm -f build-configure.log

build: configure
	@cmake --build --preset release -j $(JOBS)

# The main job (for now): build the demo avatar, render a turntable of it walking, and say where.
run: build
	@mkdir -p $(DEMO_DIR)
	@build/release/tools/splatcast make-demo -o $(DEMO_DIR)/demo.sca
	@build/release/tools/splatcast info $(DEMO_DIR)/demo.sca | head -4
	@build/release/tools/splatcast render $(DEMO_DIR)/demo.sca --motion walk --turntable 12 -o $(DEMO_DIR)/turntable.png
	@build/release/tools/splatcast render $(DEMO_DIR)/demo.sca --motion squat --frame 30 --azimuth 30 -o $(DEMO_DIR)/squat.png
	@build/release/tools/splatcast render $(DEMO_DIR)/demo.sca --motion wave --frame 20 --azimuth -20 -o $(DEMO_DIR)/wave.png
	@echo "demo avatar:  $(DEMO_DIR)/demo.sca"
	@echo "turntable:    $(DEMO_DIR)/turntable_000.png .. turntable_011.png (walking)"
	@echo "poses:        $(DEMO_DIR)/squat.png $(DEMO_DIR)/wave.png"

build-asan: deps
	@cmake --preset asan > build-configure.log 2>&1 || { cat build-configure.log; exit 1; }
	@rm -f build-configure.log
	@cmake --build --preset asan -j $(JOBS)

test-release: build
	@ctest --preset release -j $(JOBS)

# Sanitizer build: every unit test under ASan+UBSan, then each fuzz target for a bounded time.
test-asan: build-asan
	@ctest --preset asan -j $(JOBS)

test: test-release test-asan
	@echo "make test: release and ASan+UBSan suites passed"

bench: build
	@build/release/bench/bench_model_size
	@build/release/bench/bench_decode
	@build/release/bench/bench_raster
	@build/release/bench/bench_vk

clean:
	rm -rf build
