# splatcast::core — the avatar itself: model file, skeleton, reference decoder and rasterizer,
# image/PLY/pose I/O, demo avatar.
add_library(splatcast_core STATIC
  src/bvh.cpp
  src/camera.cpp
  src/decoder.cpp
  src/demo_avatar.cpp
  src/file_io.cpp
  src/half.cpp
  src/image.cpp
  src/model_data.cpp
  src/model_file.cpp
  src/model_pack.cpp
  src/motion.cpp
  src/npz.cpp
  src/ply.cpp
  src/pose.cpp
  src/pose_track.cpp
  src/pruning.cpp
  src/rasterizer.cpp
  src/result.cpp
  src/sha256.cpp
  src/skeleton.cpp
  src/spatial_grid.cpp
  src/thread_pool.cpp)
target_include_directories(splatcast_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(splatcast_core
  PUBLIC splatcast::proto splatcast::contract Eigen3::Eigen fmt::fmt Threads::Threads
  PRIVATE splatcast::warnings PNG::PNG ZLIB::ZLIB OpenSSL::Crypto nlohmann_json::nlohmann_json)
add_library(splatcast::core ALIAS splatcast_core)
