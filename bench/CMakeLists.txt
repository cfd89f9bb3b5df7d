# Benchmarks: programs that print a table each, with their baseline measured in the same run.
foreach(b decode raster model_size)
  add_executable(bench_${b} bench_${b}.cpp)
  target_link_libraries(bench_${b} PRIVATE splatcast::core splatcast::warnings)
endforeach()
add_executable(bench_model_pack bench_model_pack.cpp)
target_link_libraries(bench_model_pack PRIVATE splatcast::core splatcast::vk splatcast::warnings)
add_executable(bench_vk bench_vk.cpp)
target_link_libraries(bench_vk PRIVATE splatcast::core splatcast::vk splatcast::warnings)
add_executable(bench_vk_room bench_vk_room.cpp)
target_link_libraries(bench_vk_room PRIVATE splatcast::core splatcast::vk splatcast::warnings)
add_executable(bench_landmarks bench_landmarks.cpp)
target_link_libraries(bench_landmarks PRIVATE splatcast::core splatcast::mocap splatcast::warnings)
add_executable(bench_hash bench_hash.cpp)
target_link_libraries(bench_hash PRIVATE splatcast::core splatcast::protocol splatcast::warnings)
add_executable(bench_pose_coding bench_pose_coding.cpp)
target_link_libraries(bench_pose_coding PRIVATE splatcast::core splatcast::protocol splatcast::warnings)

# The fan-out yardstick: nats-server through cnats (pkg-config: Debian ships cnats' CMake config
# without the static library it names).
find_package(PkgConfig REQUIRED)
pkg_check_modules(BENCH_NATS REQUIRED IMPORTED_TARGET libnats)
add_executable(bench_nats_fanout bench_nats_fanout.cpp)
target_link_libraries(bench_nats_fanout PRIVATE splatcast::protocol splatcast::cli PkgConfig::BENCH_NATS nlohmann_json::nlohmann_json
                      splatcast::warnings)
