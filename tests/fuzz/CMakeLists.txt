# libFuzzer targets (clang only), each run for a bounded time from its committed seed corpus.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SPLATCAST_BUILD_FUZZ needs clang (use the asan preset)")
endif()
set(SPLATCAST_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")

set(index 0)
foreach(target model ply bvh npz pose_track)
  math(EXPR index "${index} + 1")
  set(exe fuzz_${target})
  add_executable(${exe} fuzz_targets.cpp)
  target_compile_definitions(${exe} PRIVATE SPLATCAST_FUZZ_TARGET=${index})
  target_compile_options(${exe} PRIVATE -fsanitize=fuzzer)
  target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${exe} PRIVATE splatcast::core)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus_${target})
  file(MAKE_DIRECTORY ${work})
  # New inputs go to the build folder; the committed seeds are read only.
  add_test(NAME ${exe} COMMAND ${exe} -max_total_time=${SPLATCAST_FUZZ_SECONDS} -rss_limit_mb=2048 -timeout=10
                                  -print_final_stats=1 ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  set_tests_properties(${exe} PROPERTIES TIMEOUT 300 LABELS fuzz)
endforeach()
