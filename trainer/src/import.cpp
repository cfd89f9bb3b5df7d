// Recording import: calibration + videos/image folders → undistorted, resized, synchronised frames.
#include "splatcast/train/import.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "splatcast/core/file_io.h"
#include "splatcast/core/text.h"
#include "splatcast/train/capture.h"
#include "splatcast/train/video.h"

namespace splatcast::train {
namespace {

using core::make_error;
using json = nlohmann::json;
namespace fs = std::filesystem;

std::string frame_file(int frame) { return frame_file_name(static_cast<uint32_t>(frame)); }

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_video_file(const fs::path& p) {
  static const char* exts[] = {".mp4", ".mkv", ".avi", ".mov", ".webm", ".m4v", ".mpg", ".mpeg", ".ts"};
  const std::string e = lower(p.extension().string());
  return std::any_of(std::begin(exts), std::end(exts), [&](const char* x) { return e == x; });
}
bool is_image_file(const fs::path& p) {
  const std::string e = lower(p.extension().string());
  return e == ".png" || e == ".jpg" || e == ".jpeg";
}

// One camera's frames in order: a video, or a folder of images sorted by name.
class FrameSource {
 public:
  static core::Result<FrameSource> open(const fs::path& path) {
    FrameSource s;
    s.path_ = path;
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      for (const auto& e : fs::directory_iterator(path, ec)) {
        if (e.is_regular_file() && is_image_file(e.path())) s.files_.push_back(e.path());
        if (s.files_.size() > 1'000'000) return make_error("{}: more than a million images", path.string());
      }
      if (ec) return make_error("{}: cannot list ({})", path.string(), ec.message());
      if (s.files_.empty()) return make_error("{}: no .png or .jpg images in the folder", path.string());
      std::sort(s.files_.begin(), s.files_.end());
      core::ImageRGB8 first;
      auto r = read_image(s.files_[0], first);
      if (!r) return r.error();
      s.info_.codec = *r;
      s.info_.width = first.width;
      s.info_.height = first.height;
      s.info_.frames = static_cast<int64_t>(s.files_.size());
      return s;
    }
    auto v = VideoReader::open(path);
    if (!v) return v.error();
    s.info_ = v->info();
    s.video_ = std::make_unique<VideoReader>(std::move(*v));
    return s;
  }
  const VideoInfo& info() const { return info_; }
  bool is_folder() const { return !video_; }
  const fs::path& path() const { return path_; }
  /// The next frame; false at the end. Errors name the file and the frame.
  core::Result<bool> next(core::ImageRGB8& out) {
    if (video_) {
      auto r = video_->next(out);
      if (!r) return make_error("frame {}: {}", video_->decoded(), r.message());
      return *r;
    }
    if (next_file_ >= files_.size()) return false;
    const auto& file = files_[next_file_++];
    auto r = read_image(file, out);
    if (!r) return r.error();
    if (out.width != info_.width || out.height != info_.height) {
      return make_error("{}: {}x{}, the folder's first image is {}x{}", file.string(), out.width, out.height, info_.width, info_.height);
    }
    return true;
  }

 private:
  // One image through libavformat's image reader (PNG, JPEG): its codec name.
  static core::Result<std::string> read_image(const fs::path& file, core::ImageRGB8& out) {
    std::string codec;
    auto img = read_image_file(file, &codec);
    if (!img) return img.error();
    out = std::move(img).value();
    return codec;
  }
  fs::path path_;
  VideoInfo info_;
  std::unique_ptr<VideoReader> video_;
  std::vector<fs::path> files_;
  size_t next_file_ = 0;
};

// The calibrated camera as the source's pictures show it: the calibration's when sizes agree; a
// few pixels short on the right or bottom (codecs pad to 16) kept as a crop with the same
// principal point; the same shape at another size scaled; anything else refused.
core::Result<core::Camera> camera_for_source(const CalibratedCamera& cal, int width, int height, int max_difference, std::string& note) {
  core::Camera c = cal.camera;
  if (width == c.width && height == c.height) return c;
  const int dw = c.width - width, dh = c.height - height;
  if (dw >= 0 && dh >= 0 && dw <= max_difference && dh <= max_difference) {
    note = fmt::format("its pictures are {}x{}, the calibration's {}x{}: read as the same sensor cropped by {} column(s) on the right and {} row(s) "
                       "at the bottom (codec padding), principal point kept",
                       width, height, c.width, c.height, dw, dh);
    c.width = width;
    c.height = height;
    return c;
  }
  const double sx = static_cast<double>(width) / c.width, sy = static_cast<double>(height) / c.height;
  if (std::abs(sx - sy) < 0.005 * std::max(sx, sy)) {
    note = fmt::format("its pictures are {}x{}, the calibration's {}x{}: intrinsics scaled by {:.4f}", width, height, c.width, c.height, sx);
    c.fx *= sx;
    c.cx *= sx;
    c.fy *= sy;
    c.cy *= sy;
    c.width = width;
    c.height = height;
    return c;
  }
  return make_error("its pictures are {}x{}, the calibration says {}x{}: neither a codec's padding (at most {} pixels) nor the same shape scaled",
                    width, height, c.width, c.height, max_difference);
}

}  // namespace

fs::path temporary_folder_for(const fs::path& output, const char* what) {
  const fs::path parent = output.has_parent_path() ? output.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(parent, ec);
  const fs::path tmp = parent / fmt::format(".{}.{}-{}", output.filename().string(), what, ::getpid());
  fs::remove_all(tmp, ec);
  return tmp;
}

core::Status move_folder_into_place(const fs::path& tmp, const fs::path& output, bool overwrite) {
  std::error_code ec;
  if (fs::exists(output, ec)) {
    if (!overwrite) return make_error("{}: already exists (choose another folder, or overwrite it)", output.string());
    const fs::path old = temporary_folder_for(output, "replaced");
    fs::rename(output, old, ec);
    if (ec) return make_error("{}: cannot move the old folder aside ({})", output.string(), ec.message());
    fs::rename(tmp, output, ec);
    if (ec) {
      std::error_code ec2;
      fs::rename(old, output, ec2);
      return make_error("{}: cannot move the new folder into place ({})", output.string(), ec.message());
    }
    fs::remove_all(old, ec);
    return core::ok_status();
  }
  fs::rename(tmp, output, ec);
  if (ec) return make_error("{}: cannot move the new folder into place ({})", output.string(), ec.message());
  return core::ok_status();
}

core::Camera scaled_camera(const core::Camera& camera, double scale) {
  core::Camera c = camera;
  c.width = std::max(1, static_cast<int>(std::lround(camera.width * scale)));
  c.height = std::max(1, static_cast<int>(std::lround(camera.height * scale)));
  const double sx = static_cast<double>(c.width) / camera.width, sy = static_cast<double>(c.height) / camera.height;
  c.fx *= sx;
  c.cx *= sx;
  c.fy *= sy;
  c.cy *= sy;
  return c;
}

Undistorter::Undistorter(const core::Camera& source, const LensDistortion& distortion, const core::Camera& out)
    : width_(out.width), height_(out.height), src_width_(source.width), src_height_(source.height) {
  // Enough samples per axis that every source pixel under an output pixel is read (a box filter).
  const double shrink = std::max(source.fx / out.fx, source.fy / out.fy);
  per_axis_ = std::clamp(static_cast<int>(std::ceil(shrink - 1e-6)), 1, 8);
  const int n = per_axis_;
  map_.resize(static_cast<size_t>(width_) * height_ * n * n * 2);
  size_t k = 0;
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          // A sample point of the output pixel (its area is [u, u+1) x [v, v+1)), through the lens.
          const double px = u + (i + 0.5) / n, py = v + (j + 0.5) / n;
          const double x = (px - out.cx) / out.fx, y = (py - out.cy) / out.fy;
          const auto d = distort_normalized(distortion, x, y);
          map_[k++] = static_cast<float>(source.fx * d[0] + source.cx - 0.5);
          map_[k++] = static_cast<float>(source.fy * d[1] + source.cy - 0.5);
        }
      }
    }
  }
}

core::ImageRGB8 Undistorter::apply(const core::ImageRGB8& src) const {
  core::ImageRGB8 out;
  out.width = width_;
  out.height = height_;
  out.pixels.assign(static_cast<size_t>(width_) * height_ * 3, 0);
  const int samples = per_axis_ * per_axis_;
  const float* m = map_.data();
  const auto at = [&](int x, int y, int ch) -> float {
    if (x < 0 || y < 0 || x >= src.width || y >= src.height) return 0.0f;  // outside the sensor: black
    return src.pixels[(static_cast<size_t>(y) * src.width + x) * 3 + ch];
  };
  for (size_t p = 0; p < static_cast<size_t>(width_) * height_; ++p) {
    float acc[3] = {0, 0, 0};
    for (int s = 0; s < samples; ++s, m += 2) {
      const float sx = m[0], sy = m[1];
      const int x0 = static_cast<int>(std::floor(sx)), y0 = static_cast<int>(std::floor(sy));
      const float fx = sx - x0, fy = sy - y0;
      for (int ch = 0; ch < 3; ++ch) {
        const float top = at(x0, y0, ch) * (1 - fx) + at(x0 + 1, y0, ch) * fx;
        const float bottom = at(x0, y0 + 1, ch) * (1 - fx) + at(x0 + 1, y0 + 1, ch) * fx;
        acc[ch] += top * (1 - fy) + bottom * fy;
      }
    }
    for (int ch = 0; ch < 3; ++ch) out.pixels[p * 3 + ch] = static_cast<uint8_t>(std::clamp(acc[ch] / samples + 0.5f, 0.0f, 255.0f));
  }
  return out;
}

std::filesystem::path Recording::image_path(const std::string& camera, int frame) const { return dir / "images" / camera / frame_file(frame); }
std::filesystem::path Recording::person_path(const std::string& camera, int frame) const { return dir / "person" / camera / frame_file(frame); }

core::Result<ImportReport> import_recording(const ImportOptions& o, const ImportProgress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  if (o.output.empty()) return make_error("import: no output folder");
  if (!(o.scale > 0.01 && o.scale <= 1.0)) return make_error("import: scale {} is outside (0.01, 1]", o.scale);
  if (o.step < 1 || o.first < 0 || o.count < 0) return make_error("import: first, count and step must be non-negative (step at least 1)");
  std::error_code ec;
  if (fs::exists(o.output, ec) && !o.overwrite) return make_error("{}: already exists (choose another folder, or overwrite it)", o.output.string());

  // The calibration and the cameras to import.
  ImageSizes sizes;  // EasyMocap calibrations without sizes take them from the sources
  std::map<std::string, fs::path> sources = o.sources;
  if (sources.empty() && o.media_dir.empty()) return make_error("import: name the videos (camera=file) or the folder that holds them");
  auto listed = [&]() -> core::Result<std::map<std::string, fs::path>> {
    std::map<std::string, fs::path> found;
    if (o.media_dir.empty()) return found;
    if (!fs::is_directory(o.media_dir, ec)) return make_error("{}: not a folder", o.media_dir.string());
    for (const auto& e : fs::directory_iterator(o.media_dir, ec)) {
      const auto& p = e.path();
      if ((e.is_regular_file() && is_video_file(p)) || e.is_directory()) {
        const std::string id = e.is_directory() ? p.filename().string() : p.stem().string();
        if (found.count(id)) return make_error("{}: two sources for camera '{}': {} and {}", o.media_dir.string(), core::printable(id), found[id].string(), p.string());
        found[id] = p;
      }
    }
    return found;
  }();
  if (!listed) return listed.error();
  for (const auto& [id, path] : *listed) sources.emplace(id, path);
  // Sizes for calibrations that carry none: a video's header, or a folder's first image.
  for (const auto& [id, path] : sources) {
    auto s = FrameSource::open(path);
    if (s) sizes[id] = {s->info().width, s->info().height};
  }
  auto calibrated = read_calibration(o.calibration, sizes);
  if (!calibrated) return calibrated.error();
  std::vector<const CalibratedCamera*> chosen;
  std::map<std::string, const CalibratedCamera*> by_name;
  for (const auto& c : *calibrated) by_name[c.name] = &c;
  if (!o.cameras.empty()) {
    for (const auto& id : o.cameras) {
      if (!by_name.count(id)) return make_error("camera '{}' is not in {}", core::printable(id), o.calibration.string());
      chosen.push_back(by_name[id]);
    }
  } else {
    for (const auto& c : *calibrated) {
      if (c.active) chosen.push_back(&c);
    }
  }
  if (chosen.empty()) return make_error("{}: no active camera to import", o.calibration.string());
  for (const auto* c : chosen) {
    if (!valid_camera_id(c->name)) {
      return make_error("{}: camera name '{}' cannot be a folder name (1-64 of A-Z a-z 0-9 _ -)", o.calibration.string(), core::printable(c->name));
    }
    if (!sources.count(c->name)) {
      return make_error("camera '{}' of {} has no video or image folder{}", core::printable(c->name), o.calibration.string(),
                        o.media_dir.empty() ? "" : " in " + o.media_dir.string());
    }
  }
  if (o.cameras.empty()) {
    // Every source must be a calibrated camera (a typo in a name should not vanish silently).
    for (const auto& [id, path] : sources) {
      if (!by_name.count(id)) {
        if (o.sources.count(id) || !fs::is_directory(path)) {
          return make_error("{}: no camera '{}' in {}; its cameras: {}", path.string(), core::printable(id), o.calibration.string(), [&] {
            std::string names;
            for (const auto& c : *calibrated) names += (names.empty() ? "" : ", ") + c.name;
            return names;
          }());
        }
      }
    }
  }
  for (const auto& offset : o.offsets) {
    const std::string& id = offset.first;
    const int off = offset.second;
    if (std::none_of(chosen.begin(), chosen.end(), [&](const CalibratedCamera* c) { return c->name == id; })) {
      return make_error("offset for '{}': not a camera being imported", core::printable(id));
    }
    if (off < 0) return make_error("offset for '{}': {} is negative (give the other cameras the positive difference)", id, off);
  }

  // The temporary folder beside the destination, removed unless the import completes.
  const fs::path tmp = temporary_folder_for(o.output, "importing");
  if (!fs::create_directories(tmp / "images", ec)) return make_error("{}: cannot create ({})", tmp.string(), ec.message());
  TemporaryFolder guard{tmp};

  ImportReport report;
  report.output = o.output;
  std::vector<int> written;
  double fps = 0;
  std::string fps_camera;
  for (const auto* cal : chosen) {
    const auto tc = std::chrono::steady_clock::now();
    const fs::path& path = sources[cal->name];
    auto src = FrameSource::open(path);
    if (!src) return make_error("camera '{}': {}", cal->name, src.message());
    ImportedCamera ic;
    ic.id = cal->name;
    ic.source = path;
    ic.codec = src->info().codec;
    ic.source_width = src->info().width;
    ic.source_height = src->info().height;
    ic.fps = src->info().fps;
    ic.distortion = cal->distortion;
    ic.offset = o.offsets.count(cal->name) ? o.offsets.at(cal->name) : 0;
    if (ic.fps > 0 && !src->is_folder()) {
      if (fps == 0) {
        fps = ic.fps;
        fps_camera = ic.id;
      } else if (std::abs(ic.fps - fps) > 0.001 * fps) {
        return make_error("camera '{}' ({}) runs at {:.3f} fps, camera '{}' at {:.3f}: resample the recording to one rate first", ic.id, path.string(), ic.fps,
                          fps_camera, fps);
      }
    }
    auto source_cam = camera_for_source(*cal, ic.source_width, ic.source_height, o.max_size_difference, ic.note);
    if (!source_cam) return make_error("camera '{}' ({}): {}", ic.id, path.string(), source_cam.message());
    if (!ic.note.empty()) report.warnings.push_back(fmt::format("camera '{}': {}", ic.id, ic.note));
    ic.camera = scaled_camera(*source_cam, o.scale);
    ic.scale = ic.camera.fx / source_cam->fx;
    const Undistorter undistort(*source_cam, cal->distortion, ic.camera);
    const fs::path dir = tmp / "images" / ic.id;
    fs::create_directories(dir, ec);
    // Output frame k is clock frame first + k·step, the source's frame offset + that.
    int k = 0;
    int64_t index = 0;
    core::ImageRGB8 frame;
    auto last_say = tc;
    while (o.count == 0 || k < o.count) {
      auto r = src->next(frame);
      if (!r) return make_error("camera '{}' ({}): {}", ic.id, path.string(), r.message());
      if (!*r) break;
      const int64_t wanted = ic.offset + o.first + static_cast<int64_t>(k) * o.step;
      if (index++ != wanted) continue;
      if (frame.width != ic.source_width || frame.height != ic.source_height) {
        return make_error("camera '{}' ({}): frame {} is {}x{}, the stream's first {}x{}", ic.id, path.string(), index - 1, frame.width, frame.height,
                          ic.source_width, ic.source_height);
      }
      if (auto s = core::write_png(dir / frame_file(k), undistort.apply(frame)); !s) return make_error("camera '{}': {}", ic.id, s.message());
      ++k;
      const auto now = std::chrono::steady_clock::now();
      if (now - last_say > std::chrono::seconds(5)) {
        say(fmt::format("  {}: {} frames so far", ic.id, k));
        last_say = now;
      }
    }
    // Frames the source holds beyond the last one wanted are not decoded; count only what was read.
    ic.source_frames = src->info().frames > 0 ? src->info().frames : index;
    if (k == 0) {
      return make_error("camera '{}' ({}): no frame at {} (its offset {} + first {}): it holds {} frames", ic.id, path.string(), ic.offset + o.first, ic.offset,
                        o.first, index);
    }
    written.push_back(k);
    say(fmt::format("import: {} {} {}x{}{} → {}x{}, {} frames from its frame {}, {} samples a pixel, {:.1f} s", ic.id, ic.codec, ic.source_width, ic.source_height,
                    ic.fps > 0 ? fmt::format(" {:.2f} fps", ic.fps) : "", ic.camera.width, ic.camera.height, k, ic.offset + o.first,
                    undistort.samples_per_pixel(), std::chrono::duration<double>(std::chrono::steady_clock::now() - tc).count()));
    report.cameras.push_back(std::move(ic));
  }
  // Every camera on one clock: the frames they all have.
  const int n = *std::min_element(written.begin(), written.end());
  for (size_t i = 0; i < report.cameras.size(); ++i) {
    if (written[i] > n) {
      const auto& shortest = report.cameras[std::min_element(written.begin(), written.end()) - written.begin()];
      report.warnings.push_back(fmt::format("camera '{}' has {} frames from its offset, camera '{}' only {}: the recording keeps the {} every camera has",
                                            report.cameras[i].id, written[i], shortest.id, n, n));
      for (int k = n; k < written[i]; ++k) fs::remove(tmp / "images" / report.cameras[i].id / frame_file(k), ec);
    }
  }
  for (int k = 0; k < n; ++k) report.frames.push_back(k);
  report.fps = fps / o.step;

  json j;
  j["format"] = "splatcast-recording";
  j["version"] = 1;
  j["name"] = o.name.empty() ? o.output.filename().string() : o.name;
  if (!o.source.empty()) j["source"] = o.source;
  j["fps"] = report.fps;
  j["frames"] = n;
  j["calibration"] = fs::absolute(o.calibration).lexically_normal().string();
  j["clock"] = {{"first", o.first}, {"step", o.step}};
  j["cameras"] = json::array();
  for (const auto& c : report.cameras) {
    json cj = json::parse(core::camera_to_json(c.camera));
    cj["id"] = c.id;
    cj["source"] = {{"file", fs::absolute(c.source).lexically_normal().string()}, {"codec", c.codec}, {"width", c.source_width}, {"height", c.source_height},
                    {"fps", c.fps}, {"frames", c.source_frames}, {"offset", c.offset}, {"scale", c.scale},
                    {"distortion", {{"k1", c.distortion.k1}, {"k2", c.distortion.k2}, {"k3", c.distortion.k3}, {"p1", c.distortion.p1}, {"p2", c.distortion.p2}}}};
    if (!c.note.empty()) cj["source"]["note"] = c.note;
    j["cameras"].push_back(cj);
  }
  j["warnings"] = report.warnings;
  const std::string text = j.dump(1);
  if (auto s = core::write_file_atomic(tmp / "recording.json", std::as_bytes(std::span(text)), "recording.json"); !s) return s.error();

  if (auto st = move_folder_into_place(tmp, o.output, o.overwrite); !st) return st.error();
  guard.release();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

core::Result<Recording> load_recording(const std::filesystem::path& dir) {
  auto bytes = core::read_file_bytes(dir / "recording.json", 64u << 20, "recording.json");
  if (!bytes) return bytes.error();
  return parse_recording_json(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()), dir);
}

core::Result<Recording> parse_recording_json(std::string_view text, const std::filesystem::path& dir) try {
  const auto file = dir / "recording.json";
  if (text.size() > (64u << 20)) return make_error("{}: {} bytes exceeds the limit of 64 MiB", file.string(), text.size());
  const json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return make_error("{}: not a JSON object", file.string());
  if (j.value("format", "") != "splatcast-recording" || j.value("version", 0) != 1) return make_error("{}: not a splatcast-recording version 1", file.string());
  Recording r;
  r.dir = dir;
  r.name = j.value("name", dir.filename().string());
  r.fps = j.value("fps", 0.0);
  if (j.contains("source")) {
    if (!j["source"].is_string() || j["source"].get<std::string>().size() > 1024) return make_error("{}: 'source' must be a string of at most 1024 bytes", file.string());
    r.source = j["source"].get<std::string>();
  }
  const int n = j.value("frames", 0);
  if (n < 1 || n > 100000) return make_error("{}: 'frames' must be 1..100000", file.string());
  for (int k = 0; k < n; ++k) r.frames.push_back(k);
  if (!j.contains("cameras") || !j["cameras"].is_array() || j["cameras"].empty() || j["cameras"].size() > 256) {
    return make_error("{}: 'cameras' must be an array of 1..256 cameras", file.string());
  }
  for (const auto& cj : j["cameras"]) {
    if (!cj.is_object() || !cj.contains("id") || !cj["id"].is_string() || !valid_camera_id(cj["id"].get<std::string>())) {
      return make_error("{}: a camera without a valid 'id' (1-64 of A-Z a-z 0-9 _ -)", file.string());
    }
    auto cam = core::camera_from_json(cj.dump());
    if (!cam) return make_error("{}: camera '{}': {}", file.string(), core::printable(cj["id"].get<std::string>()), cam.message());
    RecordingCamera rc{cj["id"].get<std::string>(), *cam, 1.0};
    if (cj.contains("source") && cj["source"].is_object()) rc.scale = cj["source"].value("scale", 1.0);
    if (!(rc.scale > 0.001 && rc.scale <= 1000)) return make_error("{}: camera '{}': source.scale {} is not a plausible scale", file.string(), core::printable(rc.id), rc.scale);
    r.cameras.push_back(std::move(rc));
  }
  return r;
} catch (const json::exception& e) {  // a field of an unexpected type
  return make_error("{}: {}", (dir / "recording.json").string(), e.what());
}

}  // namespace splatcast::train
