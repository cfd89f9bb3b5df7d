// Video files of real recordings (issue 24), decoded with Debian's libavformat/libavcodec into
// 8-bit RGB frames: H.264, VP9 and whatever else the system's libav decodes. A video is untrusted
// input: its size, frame count and duration are bounded, and a file that will not open or decode
// gets an error naming the file and the frame.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "splatcast/core/image.h"
#include "splatcast/core/result.h"

namespace splatcast::train {

struct VideoInfo {
  std::string codec;       // libav's name: "h264", "vp9", …
  int width = 0, height = 0;
  double fps = 0;          // the stream's average frame rate
  int64_t frames = 0;      // as the container says (0 when it does not); decoding counts the truth
  double duration_s = 0;
  int rotation_degrees = 0;  // a display rotation the container asks for (not applied)
};

struct VideoLimits {
  int max_side = 8192;
  int64_t max_frames = 1'000'000;
};

class VideoReader {
 public:
  static core::Result<VideoReader> open(const std::filesystem::path& path, const VideoLimits& limits = {});
  VideoReader(VideoReader&&) noexcept;
  VideoReader& operator=(VideoReader&&) noexcept;
  ~VideoReader();

  const VideoInfo& info() const;
  /// The next frame as RGB8 into `out` (true), or false at the end of the video.
  core::Result<bool> next(core::ImageRGB8& out);
  /// Frames decoded so far.
  int64_t decoded() const;

 private:
  struct State;
  explicit VideoReader(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

/// One picture file (PNG, JPEG, anything libavformat's image reader opens) as RGB8; `codec`
/// (optional) gets libav's name for it ("png", "mjpeg", …). Errors name the file.
core::Result<core::ImageRGB8> read_image_file(const std::filesystem::path& path, std::string* codec = nullptr);

/// Writes `image` as a baseline JPEG (libavcodec's MJPEG encoder, 4:2:0) at `quality` 1..31
/// (libav's qscale: lower is better). For datasets in layouts that keep JPEGs (the tests' EasyMocap fixture).
core::Status write_jpeg(const core::ImageRGB8& image, const std::filesystem::path& path, int quality = 2);

}  // namespace splatcast::train
