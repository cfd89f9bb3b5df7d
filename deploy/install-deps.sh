#!/usr/bin/env bash
# Installs every build and test dependency of Splatcast on Debian 12 (run as root). Idempotent:
# packages already present are left alone, and nothing is downloaded when all of them are.
set -euo pipefail

PACKAGES=(
  # toolchains and build
  build-essential cmake ninja-build pkg-config python3 clang-14 libclang-rt-14-dev libfuzzer-14-dev
  # libraries
  libeigen3-dev libspdlog-dev libfmt-dev libprotobuf-dev protobuf-compiler libpng-dev zlib1g-dev
  nlohmann-json3-dev
  # networking: Boost.Asio/Beast (header-only), gRPC C++ with its protoc plugin
  libboost1.81-dev libgrpc++-dev protobuf-compiler-grpc
  # several server nodes: the NATS C client and the NATS server (tests start it on loopback)
  libnats-dev nats-server
  # Vulkan: headers and loader, Mesa's lavapipe (CPU Vulkan 1.3), the GLSL compiler, validation layers
  libvulkan-dev mesa-vulkan-drivers glslang-tools vulkan-validationlayers
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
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
echo "install-deps: done"
