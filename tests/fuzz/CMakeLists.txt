# libFuzzer targets (clang only), one source per target (fuzz_<name>.cpp), each run for a bounded
# time from its committed seed corpus (corpus/<name>/).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SPLATCAST_BUILD_FUZZ needs clang (use the asan preset)")
endif()
set(SPLATCAST_FUZZ_SECONDS 12 CACHE STRING "Seconds each fuzz target runs under ctest")

# splatcast_fuzz(name libraries...): fuzz_<name> from fuzz_<name>.cpp, registered as a ctest test.
function(splatcast_fuzz name)
  set(exe fuzz_${name})
  add_executable(${exe} fuzz_${name}.cpp)
  target_compile_options(${exe} PRIVATE -fsanitize=fuzzer)
  target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${exe} PRIVATE ${ARGN})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus_${name})
  file(MAKE_DIRECTORY ${work})
  # New inputs go to the build folder; the committed seeds are read only.
  add_test(NAME ${exe} COMMAND ${exe} -max_total_time=${SPLATCAST_FUZZ_SECONDS} -rss_limit_mb=2048 -timeout=10
                                  -print_final_stats=1 ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(${exe} PROPERTIES TIMEOUT 300 LABELS fuzz)
endfunction()

splatcast_fuzz(model splatcast::core)
splatcast_fuzz(ply splatcast::core)
splatcast_fuzz(bvh splatcast::core)
splatcast_fuzz(npz splatcast::core)
splatcast_fuzz(pose_track splatcast::core)
splatcast_fuzz(envelope splatcast::server)
splatcast_fuzz(capture splatcast::train)
splatcast_fuzz(calibration splatcast::train)
splatcast_fuzz(track splatcast::train)
splatcast_fuzz(static_path splatcast::server)
splatcast_fuzz(vmc splatcast::mocap)
splatcast_fuzz(recording splatcast::protocol)
