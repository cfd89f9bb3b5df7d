# splatcast::train — the trainer (DESIGN §8). So far: the differentiable rasterizer (forward as
# the CPU reference, hand-written backward) and the covariance/quaternion backward.
add_library(splatcast_train STATIC
  src/covariance.cpp
  src/diff_raster.cpp)
target_include_directories(splatcast_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(splatcast_train PUBLIC splatcast::core PRIVATE splatcast::warnings)
add_library(splatcast::train ALIAS splatcast_train)
