# Splatcast quick start. `make run` and `make test` are the two commands of the README; both set up
# everything they need first (Debian packages via deploy/install-deps.sh, then CMake presets).
SHELL := /bin/bash
, := ,
JOBS ?= $(shell nproc)
DEMO_DIR ?= build/demo

.PHONY: run test deps configure build build-asan test-release test-asan bench bench-join bench-coding bench-server bench-cluster bench-web bench-camera bench-camera-motion bench-ablation bench-ablation-studio bench-sweep bench-real demo-avatar real-avatar web-codegen clean

deps:
	@bash deploy/install-deps.sh

configure: deps
	@cmake --preset release > build-configure.log 2>&1 || { cat build-configure.log; exit 1; }
	@rm -f build-configure.log

build: configure
	@cmake --build --preset release -j $(JOBS)

# The main job: the streaming server with the demo avatar and a looping demo motion in room "demo"
# (HTTP + WebSocket on :8080, gRPC on :50051, loopback only). Ctrl-C drains and stops it.
HTTP_PORT ?= 8080
GRPC_PORT ?= 50051
# The avatar is the trained one committed in assets/ (`make demo-avatar` retrains it);
# DEMO=procedural serves the 200K procedural demo avatar instead.
DEMO ?= trained
# The avatars are served packed (docs/model-packing.md: 7.2 -> 2.9 MB for the trained demo);
# PACK=0 serves the f16 files as they are.
PACK ?= 1
serve_model = $(if $(filter 1,$(PACK)),build/release/bin/splatcast pack $(1) $(2) > /dev/null,cp $(1) $(2))
run: build
	@mkdir -p $(DEMO_DIR)/avatars
	@rm -f $(DEMO_DIR)/avatars/*.sca
	@if [ "$(DEMO)" = procedural ] || [ ! -f assets/demo-avatar.sca ]; then \
	  test -f $(DEMO_DIR)/demo.sca || build/release/bin/splatcast make-demo -o $(DEMO_DIR)/demo.sca; \
	  $(call serve_model,$(DEMO_DIR)/demo.sca,$(DEMO_DIR)/avatars/demo.sca); \
	else $(call serve_model,assets/demo-avatar.sca,$(DEMO_DIR)/avatars/demo.sca); fi
	@if [ -f assets/real-avatar.sca ]; then $(call serve_model,assets/real-avatar.sca,$(DEMO_DIR)/avatars/real-avatar.sca); fi
	@build/release/bin/splatcast info $(DEMO_DIR)/avatars/demo.sca | head -4
	@echo "watch natively:  build/release/bin/splatcast-client --server ws://127.0.0.1:$(HTTP_PORT) --room demo -o $(DEMO_DIR)/view/frame.png"
	@echo "publish a BVH:   build/release/bin/splatcast-publish --server ws://127.0.0.1:$(HTTP_PORT) --room demo --source ../shared/data/<file>.bvh --offset 1,0"
	@exec build/release/bin/splatcast-server --avatars $(DEMO_DIR)/avatars --http-port $(HTTP_PORT) --grpc-port $(GRPC_PORT) \
	  --demo-room demo $(if $(wildcard assets/real-avatar.sca),--demo-avatars demo$(,)real-avatar --demo-motion walk$(,)real-avatar=assets/real-avatar-motion.spt,--demo-motion walk)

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
	@build/release/bench/bench_vk_room
	@bash bench/bench_fanout.sh
	@bash bench/bench_cluster.sh
	@node bench/bench_web.mjs

# Server load: the broadcast, rooms (also with the fan-out window) and mixed workloads (batches on and off) and nats-server as the
# yardstick, median of 3 rounds (about 14 minutes here); bench/bench_fanout.sh is the quick sweep.
bench-server: build
	@bash bench/bench_server.sh

# One room over two NATS-joined nodes vs one node, and the bytes a frame costs on the NATS link.
bench-cluster: build
	@bash bench/bench_cluster.sh

# The browser client against three peer web viewers in one headless Chromium (SwiftShader): the
# donut PLY at 1280x720 on both raster paths and the peers, the streamed 200K avatar at 1080p, with
# the CPU reference and Vulkan (lavapipe) baselines. About 15 minutes here (--no-tiles: 5).
bench-web: build
	@node bench/bench_web.mjs --rounds 3 --frames 2

# Time to join (issue 26): the page's first avatar frame, f16 and packed models, throttled or not.
bench-join: build
	@node bench/bench_join.mjs --runs 2

# The pose codings and the packed models against their baselines.
bench-coding: build
	@build/release/bench/bench_pose_coding
	@build/release/bench/bench_model_pack

# Camera presence: the tracker's ms per frame, the page's solver µs and capture → viewer latency for
# MediaPipe's lite and full models beside a built-in motion publisher, on Chromium's fake camera (about 2 minutes).
bench-camera: build
	@node bench/bench_camera.mjs --seconds 15
	@build/release/bench/bench_landmarks

# Camera presence over whole clips: walk, wave and squat rendered from the front and three-quarter,
# played by the fake camera, tracked, received by a viewer and compared per joint with the truth,
# time-aligned by a bar code in each frame; with the lite model, then the full one on walk and
# wave (about 15 minutes here).
bench-camera-motion: build
	@node bench/bench_camera_motion.mjs --seconds 40 --tracker lite
	@node bench/bench_camera_motion.mjs --seconds 40 --tracker full --motions wave,walk --picture none

# The paper's ablation (local vs global-16 vs global-64, pruned vs unpruned) on the synthetic capture.
bench-ablation: build
	@bash bench/bench_ablation.sh

# The same at the medium model on the studio capture (5 rows of about 15 minutes; the capture, if
# not there, 32 more).
bench-ablation-studio: build
	@PRESET=medium SYNTH_PRESET=studio ROWS="local-pruned local-pose-pruned global16-pruned local-unpruned local-pose-unpruned" OUT=build/ablation-studio \
	  bash bench/bench_ablation.sh build/studio/capture 3000 1000 6000

# The sensitivity sweeps of K, G and B on the small model (the studio capture at 128x171), with the
# plot build/sweep/sweep.png: about 45 minutes here.
bench-sweep: build
	@bash bench/bench_sweep.sh

# Retrain the committed demo avatar: the studio synthetic capture at 256x342 (32 minutes
# here), then the medium model (60K/256/5K, K = 6K) with local pose inputs for DEMO_ITERATIONS + DEMO_STAGE2 iterations
# (the committed one: 3,000 + 1,000, about 15 minutes; the medium preset's full 9,000 + 3,000: 40).
DEMO_ITERATIONS ?= 3000
DEMO_STAGE2 ?= 1000
demo-avatar: build
	@mkdir -p build/demo-avatar assets
	@test -f build/studio/capture/capture.json || build/release/bin/splatcast-train synth --preset studio -o build/studio/capture
	@build/release/bin/splatcast-train train build/studio/capture -o assets/demo-avatar.sca --preset medium \
	  --iterations $(DEMO_ITERATIONS) --stage2 $(DEMO_STAGE2) \
	  --log build/demo-avatar/run.csv --plot build/demo-avatar/curves.png --checkpoint build/demo-avatar/checkpoint.bin --eval build/demo-avatar/eval

# A real person: the pose2sim demo recording imported, tracked (MediaPipe Pose, headless), fitted
# (skeleton and poses) and trained on three cameras and 80 frames, evaluated on the fourth camera and
# the last 20 frames, each step timed; the avatar and the subject's motion go to assets/ (what `make
# run` serves). About 35 minutes here with the small preset (REAL_PRESET=tiny: 13, a smoke-sized avatar,
# not installed).
REAL_PRESET ?= small
real-avatar: build
	@REAL_PRESET=$(REAL_PRESET) REAL_INSTALL=$(if $(filter small,$(REAL_PRESET)),1,0) bash scripts/real-avatar.sh

# The real avatar against its baselines in one run (no pose-dependent correctives; global-16), the
# same capture and budget: bench/bench_real.sh (about an hour here; runs the pipeline first if needed).
bench-real: build
	@bash bench/bench_real.sh

# Regenerate client-web/gen and client-web/vendor after changing proto/, shaders/wgsl/ or contract/contract.def.
web-codegen: deps
	@node scripts/web-codegen.mjs

clean:
	rm -rf build
