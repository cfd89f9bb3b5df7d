#!/usr/bin/env bash
# Installs every build and test dependency of Splatcast on Debian 12 (run as root). Idempotent:
# packages already present are left alone, and nothing is downloaded when all of them are.
# --build-only: just what building the programs needs (no Chromium, Node.js or npm packages;
# the server image uses it).
set -euo pipefail
BUILD_ONLY=0
[ "${1:-}" = "--build-only" ] && BUILD_ONLY=1

PACKAGES=(
  # toolchains and build
  build-essential cmake ninja-build pkg-config python3 clang-14 libclang-rt-14-dev libfuzzer-14-dev
  # libraries
  libeigen3-dev libspdlog-dev libfmt-dev libprotobuf-dev protobuf-compiler libpng-dev zlib1g-dev
  nlohmann-json3-dev
  # command lines of the programs (header-only)
  libcli11-dev
  # live mocap: OSC packets of the VMC protocol
  liboscpack-dev
  # SHA-256 (model content ids) and HMAC-SHA256 (access tokens): OpenSSL 3
  libssl-dev
  # networking: Boost.Asio/Beast (header-only), gRPC C++ with its protoc plugin
  libboost1.81-dev libgrpc++-dev protobuf-compiler-grpc
  # the WebSocket fan-out's batched sends: one io_uring per I/O thread
  liburing-dev
  # several server nodes: the NATS C client and the NATS server (tests start it on loopback)
  libnats-dev nats-server
  # Vulkan: headers and loader, Mesa's lavapipe (CPU Vulkan 1.3), the GLSL compiler, validation layers
  libvulkan-dev mesa-vulkan-drivers glslang-tools vulkan-validationlayers
  # real recordings: video decoding (H.264, VP9, …) for the capture import
  libavformat-dev libavcodec-dev libavutil-dev libswscale-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
)
if [ "$BUILD_ONLY" -eq 0 ]; then
  # the browser client's end-to-end tests: Debian's Chromium (WebGPU on SwiftShader), driven by playwright-core
  PACKAGES+=(chromium)
  # a third WebSocket client implementation (websocket-client) reads the server's data frames in the tests
  PACKAGES+=(python3-websocket)
  # Node.js (>= 18) runs the browser tests and the code generator; a machine that already has one
  # (Debian's or NodeSource's, which bundles npm) keeps it.
  command -v node >/dev/null || PACKAGES+=(nodejs)
  command -v npm >/dev/null || PACKAGES+=(npm)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# npm packages (tests and code generation only), exactly as package-lock.json pins them; skipped
# when node_modules already matches the lock file.
npm_install() {
  [ "$BUILD_ONLY" -eq 1 ] && return
  local root lock stamp
  root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  lock="$(sha256sum "$root/package-lock.json" | cut -d' ' -f1)"
  stamp="$root/node_modules/.splatcast-lock-sha256"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$lock" ]; then
    return
  fi
  local major
  major="$(node -p 'process.versions.node.split(".")[0]')"
  if [ "$major" -lt 18 ]; then
    echo "install-deps: Node.js $(node --version) is too old (the browser tests need >= 18)" >&2
    exit 1
  fi
  echo "install-deps: npm ci (playwright-core, pngjs, protobuf-es, MediaPipe Pose and Face Mesh; no browser download)"
  (cd "$root" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
  echo "$lock" > "$stamp"
}

# The browser's body and face trackers (MediaPipe Pose and Face Mesh: their wasm, graphs and models
# ship in the npm packages) are served by splatcast-server from the web root, never fetched from a
# CDN: copied from node_modules into client-web/vendor/mediapipe-{pose,face}/ (not committed) when
# missing or outdated.
copy_package() {  # copy_package PACKAGE DEST FILE_GLOB...
  local root src dst
  root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  src="$root/node_modules/@mediapipe/$1"
  dst="$root/client-web/vendor/$2"
  shift 2
  [ -f "$src/package.json" ] || { echo "install-deps: $src is missing (npm ci failed?)" >&2; exit 1; }
  if [ -f "$dst/package.json" ] && cmp -s "$src/package.json" "$dst/package.json"; then
    return
  fi
  echo "install-deps: copying $src into client-web/vendor/${dst##*/} (served by the server)"
  rm -rf "$dst.tmp" && mkdir -p "$dst.tmp"
  local f
  for f in "$@"; do cp "$src"/$f "$dst.tmp/"; done
  rm -rf "$dst" && mv "$dst.tmp" "$dst"
}
web_assets() {
  [ "$BUILD_ONLY" -eq 1 ] && return
  # Pose's heavy model (27 MB) is left out: the page uses lite and full.
  copy_package pose mediapipe-pose package.json README.md pose.js pose_web.binarypb 'pose_solution_*' \
    pose_landmark_lite.tflite pose_landmark_full.tflite
  copy_package face_mesh mediapipe-face package.json README.md face_mesh.js face_mesh.binarypb 'face_mesh_solution_*'
}

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  npm_install
  web_assets
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: run as root (missing: ${missing[*]})" >&2; exit 1; }
  SUDO="sudo"
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
npm_install
web_assets
echo "install-deps: done"
