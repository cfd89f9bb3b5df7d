# Benchmarks: programs that print a table each, with their baseline measured in the same run.
foreach(b decode raster model_size)
  add_executable(bench_${b} bench_${b}.cpp)
  target_link_libraries(bench_${b} PRIVATE splatcast::core splatcast::warnings)
endforeach()
add_executable(bench_vk bench_vk.cpp)
target_link_libraries(bench_vk PRIVATE splatcast::core splatcast::vk splatcast::warnings)
add_executable(bench_hash bench_hash.cpp)
target_link_libraries(bench_hash PRIVATE splatcast::core splatcast::protocol splatcast::warnings)
