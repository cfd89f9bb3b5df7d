# Splatcast: real-time Gaussian-splat avatar telepresence. Top-level build.
cmake_minimum_required(VERSION 3.25)
project(splatcast VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SPLATCAST_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SPLATCAST_BUILD_BENCH "Build the benchmarks under bench/" ON)
option(SPLATCAST_BUILD_FUZZ "Build the libFuzzer targets (clang only)" OFF)
option(SPLATCAST_WERROR "Treat warnings as errors" OFF)
option(SPLATCAST_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(SplatcastWarnings)

if(SPLATCAST_SANITIZE)
  # Without UBSan's vptr check: to read an object's type it first tests the vtable's memory by
  # writing it into a pipe, and in a process out of descriptors (the server at its limit, which
  # test_reliability and the soak bring it to on purpose) pipe() fails and a sound object is
  # reported as having an "invalid vptr" (seen in CI on Beast's ping operation). ASan still sees
  # every use of freed or foreign memory that the vptr check would.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # The I/O code (Boost.Beast/Asio, gRPC, protobuf and JSON templates: server, network client,
  # programs, CLI, protocol, the VMC receiver, the trainer's readers and the test programs) is
  # compiled at -O0 in this build:
  # optimising sanitizer-instrumented Beast is most of the build's time (http_server.cpp: 200 s at
  # -O2, 60 s at -O0 with clang 14 here), and those paths wait on sockets, not on the CPU. The
  # numeric code (core, renderers, trainer, landmark solver) keeps -O2 so its tests stay quick.
  set(SPLATCAST_SANITIZE_IO_OPTIONS -O0)
endif()

find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenSSL 3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(Boost 1.81 CONFIG REQUIRED COMPONENTS headers)

add_subdirectory(proto)
add_subdirectory(contract)
add_subdirectory(core)
add_subdirectory(shaders)
add_subdirectory(protocol)
add_subdirectory(cli)
add_subdirectory(mocap)
add_subdirectory(server)
add_subdirectory(client-native)
add_subdirectory(trainer)
add_subdirectory(apps)

if(SPLATCAST_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SPLATCAST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
