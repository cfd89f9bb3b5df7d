# splatcast::train — the trainer (DESIGN §8): capture format, synthetic captures, the
# differentiable decoder and rasterizer, losses, the training loop and evaluation (the program is
# apps/splatcast-train).
add_library(splatcast_train STATIC
  src/body_fit.cpp
  src/calibration.cpp
  src/capture.cpp
  src/covariance.cpp
  src/diff_decoder.cpp
  src/diff_raster.cpp
  src/figures.cpp
  src/easymocap.cpp
  src/import.cpp
  src/loss.cpp
  src/multiview.cpp
  src/synth.cpp
  src/trainer.cpp
  src/video.cpp)
target_include_directories(splatcast_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Real recordings' videos: Debian's libavformat/libavcodec/libswscale.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil libswscale)
target_link_libraries(splatcast_train PUBLIC splatcast::core PRIVATE splatcast::mocap splatcast::cli splatcast::warnings nlohmann_json::nlohmann_json PkgConfig::LIBAV)
# The readers of recordings and captures are JSON and XML parsing (see SPLATCAST_SANITIZE_IO_OPTIONS).
set_source_files_properties(src/calibration.cpp src/capture.cpp src/easymocap.cpp src/import.cpp src/multiview.cpp PROPERTIES COMPILE_OPTIONS "${SPLATCAST_SANITIZE_IO_OPTIONS}")
add_library(splatcast::train ALIAS splatcast_train)
