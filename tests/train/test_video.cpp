// Video decoding of real recordings (issue 24): the pose2sim demo's four cameras — three H.264,
// one VP9, two frame sizes — decode to 100 portrait frames each, with pictures in them, and a
// file that is not a video, or is cut short, gets an error naming it.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <vector>

#include "core/test_support.h"
#include "splatcast/train/video.h"

using namespace splatcast;
using namespace splatcast::train;

namespace {
double mean_abs_difference(const core::ImageRGB8& a, const core::ImageRGB8& b) {
  double s = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) s += std::abs(int(a.pixels[i]) - int(b.pixels[i]));
  return s / static_cast<double>(a.pixels.size());
}
double spread(const core::ImageRGB8& a) {
  double sum = 0, sq = 0;
  for (uint8_t v : a.pixels) sum += v, sq += double(v) * v;
  const double n = static_cast<double>(a.pixels.size());
  return std::sqrt(std::max(0.0, sq / n - (sum / n) * (sum / n)));
}
}  // namespace

TEST(Video, ThePose2simCamerasDecode) {
  struct Want { const char* file; const char* codec; int width; };
  for (const Want& w : {Want{"cam01.mp4", "h264", 1080}, Want{"cam02.mp4", "vp9", 1080}, Want{"cam03.mp4", "h264", 1088}, Want{"cam04.mp4", "h264", 1088}}) {
    auto video = VideoReader::open(test::shared_data(std::string("pose2sim_demo/") + w.file));
    ASSERT_TRUE(video) << video.message();
    const VideoInfo& info = video->info();
    EXPECT_EQ(info.codec.rfind(w.codec, 0), 0u) << w.file << ": " << info.codec;  // vp9 may decode as "libvpx-vp9"
    EXPECT_EQ(info.width, w.width) << w.file;
    EXPECT_EQ(info.height, 1920) << w.file;
    EXPECT_NEAR(info.fps, 60, 0.5) << w.file;
    core::ImageRGB8 frame, first, last;
    int64_t n = 0;
    for (;;) {
      auto more = video->next(frame);
      ASSERT_TRUE(more) << more.message();
      if (!*more) break;
      if (n == 0) first = frame;
      last = frame;
      ++n;
    }
    EXPECT_EQ(n, 100) << w.file;
    EXPECT_EQ(video->decoded(), n);
    ASSERT_EQ(first.width, w.width);
    ASSERT_EQ(first.pixels.size(), size_t(w.width) * 1920 * 3);
    EXPECT_GT(spread(first), 20) << w.file << ": a picture, not a flat frame";
    EXPECT_GT(mean_abs_difference(first, last), 0.5) << w.file << ": the person moves over 1.67 s";
    auto again = video->next(frame);
    ASSERT_TRUE(again);
    EXPECT_FALSE(*again) << "the end stays the end";
    std::printf("%s: %s %dx%d at %.2f fps, %lld frames decoded, spread %.1f\n", w.file, info.codec.c_str(), info.width, info.height, info.fps,
                static_cast<long long>(n), spread(first));
  }
}

TEST(Video, RefusalsNameTheFile) {
  const auto dir = std::filesystem::temp_directory_path() / "splatcast-test-video";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "notes.mp4") << "this is not a video\n";
  }
  auto notes = VideoReader::open(dir / "notes.mp4");
  ASSERT_FALSE(notes);
  EXPECT_NE(notes.message().find("notes.mp4"), std::string::npos) << notes.message();
  auto missing = VideoReader::open(dir / "missing.mp4");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("missing.mp4"), std::string::npos) << missing.message();
  // Cut short: either it does not open, or it decodes fewer frames and ends (or errs) by name.
  std::ifstream in(test::shared_data("pose2sim_demo/cam03.mp4"), std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 200000u);
  for (size_t keep : {size_t(5000), bytes.size() / 3}) {
    const auto cut = dir / ("cut" + std::to_string(keep) + ".mp4");
    std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(keep));
    auto video = VideoReader::open(cut);
    if (!video) {
      EXPECT_NE(video.message().find(cut.filename().string()), std::string::npos) << video.message();
      continue;
    }
    core::ImageRGB8 frame;
    int64_t n = 0;
    for (;;) {
      auto more = video->next(frame);
      if (!more) {
        EXPECT_NE(more.message().find(cut.filename().string()), std::string::npos) << more.message();
        break;
      }
      if (!*more) break;
      ++n;
    }
    EXPECT_LT(n, 100) << "a third of the file is not the whole video";
  }
  VideoLimits small;
  small.max_side = 1000;
  auto big = VideoReader::open(test::shared_data("pose2sim_demo/cam01.mp4"), small);
  ASSERT_FALSE(big);
  EXPECT_NE(big.message().find("1080x1920 video (1..1000"), std::string::npos) << big.message();
  std::filesystem::remove_all(dir);
}
