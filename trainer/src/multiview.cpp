// Track files, weighted multi-view triangulation with reprojection rejection, offset estimation.
#include "splatcast/train/multiview.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "splatcast/cli/args.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/text.h"

namespace splatcast::train {
namespace {

using core::make_error;
using json = nlohmann::json;

// One camera's view of one landmark.
struct Observation {
  int camera;
  double x, y;  // pixels of the recording's images
  double weight;
};

struct PointFit {
  std::optional<std::array<double, 3>> point;
  uint32_t used = 0, dropped = 0;
  std::array<double, kMaxTriangulatedCameras> error{};  // source pixels, by camera (where used)
};

// The linear (DLT) point of several views, each row scaled by its weight, on normalised image
// coordinates (well conditioned without further scaling).
std::optional<std::array<double, 3>> dlt(const std::vector<Observation>& obs, const std::vector<RecordingCamera>& cams) {
  Eigen::MatrixXd a(2 * obs.size(), 4);
  for (size_t i = 0; i < obs.size(); ++i) {
    const auto& c = cams[static_cast<size_t>(obs[i].camera)].camera;
    const auto& r = c.rotation;
    const auto& t = c.translation;
    const double xn = (obs[i].x - c.cx) / c.fx, yn = (obs[i].y - c.cy) / c.fy, w = obs[i].weight;
    for (int k = 0; k < 3; ++k) {
      a(static_cast<Eigen::Index>(2 * i), k) = w * (xn * r[6 + k] - r[k]);
      a(static_cast<Eigen::Index>(2 * i + 1), k) = w * (yn * r[6 + k] - r[3 + k]);
    }
    a(static_cast<Eigen::Index>(2 * i), 3) = w * (xn * t[2] - t[0]);
    a(static_cast<Eigen::Index>(2 * i + 1), 3) = w * (yn * t[2] - t[1]);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d x = svd.matrixV().col(3);
  if (std::abs(x[3]) < 1e-12) return std::nullopt;
  return std::array<double, 3>{x[0] / x[3], x[1] / x[3], x[2] / x[3]};
}

// The point of some views and each view's reprojection error (source pixels; behind a camera
// that sees it counts as far off), and the largest.
struct Solved {
  std::optional<std::array<double, 3>> point;
  std::array<double, kMaxTriangulatedCameras> error{};
  double worst = 1e300;
};
Solved solve(const std::vector<Observation>& obs, const std::vector<RecordingCamera>& cams) {
  Solved s;
  s.point = dlt(obs, cams);
  if (!s.point) return s;
  s.worst = 0;
  for (const auto& v : obs) {
    const auto& rc = cams[static_cast<size_t>(v.camera)];
    const auto q = project(rc.camera, *s.point);
    const double e = q ? std::hypot((*q)[0] - v.x, (*q)[1] - v.y) / rc.scale : 1e9;
    s.error[static_cast<size_t>(v.camera)] = e;
    s.worst = std::max(s.worst, e);
  }
  return s;
}

// A point from the views given. While some view lies further than the limit from the point, the
// view whose removal leaves the best agreement (the smallest worst error of the rest) is dropped —
// not simply the view furthest off: one bad view pulls the linear solution towards itself, so the
// largest residual is often a good view's.
PointFit fit_point(std::vector<Observation> obs, const std::vector<RecordingCamera>& cams, const TriangulationOptions& o) {
  PointFit f;
  while (static_cast<int>(obs.size()) >= o.min_views) {
    const Solved all = solve(obs, cams);
    if (all.point && all.worst <= o.max_error_px) {
      f.point = all.point;
      for (const auto& v : obs) f.used |= 1u << v.camera;
      f.error = all.error;
      return f;
    }
    if (static_cast<int>(obs.size()) == o.min_views) break;
    size_t drop = 0;
    double best = 1e301;
    for (size_t i = 0; i < obs.size(); ++i) {
      std::vector<Observation> rest = obs;
      rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(i));
      const double w = solve(rest, cams).worst;
      if (w < best) {
        best = w;
        drop = i;
      }
    }
    f.dropped |= 1u << obs[drop].camera;
    obs.erase(obs.begin() + static_cast<std::ptrdiff_t>(drop));
  }
  for (const auto& v : obs) f.dropped |= 1u << v.camera;  // too few agree: none of them is used
  return f;
}

std::vector<Observation> observations(const std::vector<CameraTrack>& tracks, const std::vector<int>& shifts, size_t frame, int landmark,
                                      const TriangulationOptions& o, int skip_camera = -1) {
  std::vector<Observation> obs;
  for (size_t c = 0; c < tracks.size() && c < kMaxTriangulatedCameras; ++c) {
    if (static_cast<int>(c) == skip_camera) continue;
    const int64_t k = static_cast<int64_t>(frame) + (shifts.empty() ? 0 : shifts[c]);
    if (k < 0 || k >= static_cast<int64_t>(tracks[c].frames.size()) || !tracks[c].frames[static_cast<size_t>(k)]) continue;
    const auto& l = (*tracks[c].frames[static_cast<size_t>(k)])[static_cast<size_t>(landmark)];
    if (l.visibility >= o.min_visibility) obs.push_back({static_cast<int>(c), l.x, l.y, l.visibility});
  }
  return obs;
}

}  // namespace

std::optional<std::array<double, 2>> project(const core::Camera& c, const std::array<double, 3>& p) {
  const auto& r = c.rotation;
  const auto& t = c.translation;
  const double x = r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + t[0];
  const double y = r[3] * p[0] + r[4] * p[1] + r[5] * p[2] + t[1];
  const double z = r[6] * p[0] + r[7] * p[1] + r[8] * p[2] + t[2];
  if (z < 1e-6) return std::nullopt;
  return std::array<double, 2>{c.fx * x / z + c.cx, c.fy * y / z + c.cy};
}

core::Result<CameraTrack> parse_track_json(std::string_view text, const std::string& camera, size_t frames, int width, int height) try {
  if (text.size() > (256u << 20)) return make_error("{} bytes: above the 256 MiB limit", text.size());
  const json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return make_error("not a JSON object");
  const auto text_of = [&](const char* key) { return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string(); };
  const auto int_of = [&](const char* key) { return j.contains(key) && j[key].is_number_integer() ? j[key].get<int64_t>() : int64_t{-1}; };
  if (text_of("format") != "splatcast-track" || int_of("version") != 1) return make_error("'format' must be \"splatcast-track\", 'version' 1");
  if (text_of("camera") != camera) return make_error("it is the track of camera '{}', not '{}'", core::printable(text_of("camera")), camera);
  if (int_of("width") != width || int_of("height") != height) {
    return make_error("tracked at {}x{}, the recording's camera is {}x{} (track the recording again)", int_of("width"), int_of("height"), width, height);
  }
  if (!j.contains("frames") || !j["frames"].is_array()) return make_error("'frames' must be an array");
  const auto& fj = j["frames"];
  if (fj.size() != frames) return make_error("{} frames tracked, the recording has {} (track it again)", fj.size(), frames);
  CameraTrack t;
  t.camera = camera;
  t.frames.resize(frames);
  for (size_t k = 0; k < frames; ++k) {
    const auto& f = fj[k];
    if (!f.is_object() || !f.contains("frame") || !f["frame"].is_number_integer() || f["frame"].get<int64_t>() != static_cast<int64_t>(k)) {
      return make_error("frames[{}]: needs 'frame': {}", k, k);
    }
    if (!f.contains("landmarks") || f["landmarks"].is_null()) continue;
    const auto& lj = f["landmarks"];
    if (!lj.is_array() || lj.size() != kTrackedLandmarks) return make_error("frame {}: 'landmarks' must be {} [x, y, visibility] triples or null", k, kTrackedLandmarks);
    FrameLandmarks l;
    for (size_t i = 0; i < kTrackedLandmarks; ++i) {
      const auto& p = lj[i];
      if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number()) {
        return make_error("frame {}, landmark {}: must be [x, y, visibility]", k, i);
      }
      const double x = p[0].get<double>(), y = p[1].get<double>(), v = p[2].get<double>();
      // MediaPipe places hidden points beyond the picture; twice its size is plenty.
      if (!(std::abs(x) <= 2.0 * width + 2 && std::abs(y) <= 2.0 * height + 2)) return make_error("frame {}, landmark {}: ({}, {}) is far outside the image", k, i, x, y);
      if (!(v >= 0 && v <= 1)) return make_error("frame {}, landmark {}: visibility {} is outside [0, 1]", k, i, v);
      l[i] = {static_cast<float>(x), static_cast<float>(y), static_cast<float>(v)};
    }
    t.frames[k] = l;
  }
  return t;
} catch (const json::exception& e) {  // a field of an unexpected type
  return make_error("{}", e.what());
}

core::Result<std::vector<CameraTrack>> load_tracks(const Recording& rec) {
  if (rec.cameras.size() > kMaxTriangulatedCameras) return make_error("{}: {} cameras; at most {} are triangulated", rec.dir.string(), rec.cameras.size(), kMaxTriangulatedCameras);
  std::vector<CameraTrack> out;
  for (const auto& c : rec.cameras) {
    const auto file = rec.dir / "tracks" / (c.id + ".json");
    auto bytes = core::read_file_bytes(file, 256u << 20, "track");
    if (!bytes) return make_error("{} (run scripts/track-recording.mjs on the recording first)", bytes.message());
    auto t = parse_track_json(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()), c.id, rec.frames.size(), c.camera.width,
                              c.camera.height);
    if (!t) return make_error("{}: {}", file.string(), t.message());
    out.push_back(std::move(*t));
  }
  return out;
}

Triangulation triangulate(const Recording& rec, const std::vector<CameraTrack>& tracks, const TriangulationOptions& o, const std::vector<int>& shifts) {
  Triangulation out;
  out.frames.resize(rec.frames.size());
  out.cameras.resize(rec.cameras.size());
  for (size_t c = 0; c < rec.cameras.size(); ++c) out.cameras[c].camera = rec.cameras[c].id;
  for (size_t k = 0; k < rec.frames.size(); ++k) {
    for (int l = 0; l < kTrackedLandmarks; ++l) {
      const PointFit f = fit_point(observations(tracks, shifts, k, l, o), rec.cameras, o);
      out.frames[k].points[static_cast<size_t>(l)] = f.point;
      out.frames[k].views[static_cast<size_t>(l)] = f.used;
      const bool body = std::find(kBodyLandmarks.begin(), kBodyLandmarks.end(), l) != kBodyLandmarks.end();
      if (!body) continue;
      ++(f.point ? out.body_points : out.body_points_missing);
      for (size_t c = 0; c < rec.cameras.size() && c < kMaxTriangulatedCameras; ++c) {
        if (f.used & (1u << c)) {
          out.cameras[c].errors.push_back(f.error[c]);
          ++out.cameras[c].used;
        }
        if (f.dropped & (1u << c)) ++out.cameras[c].dropped;
      }
    }
  }
  for (auto& cf : out.cameras) {
    std::vector<double> e = cf.errors;  // percentile reorders; the errors stay in landmark order
    cf.median = cli::percentile(e, 0.5);
    cf.p90 = cli::percentile(e, 0.9);
  }
  return out;
}

namespace {

// Camera c's body landmarks at its frame k + shift against the points the other cameras (at their
// shifts) triangulate for frame k: the median reprojection error (source pixels) and how many.
std::pair<double, size_t> against_others(const Recording& rec, const std::vector<CameraTrack>& tracks, size_t c, int shift,
                                         const std::vector<std::array<std::optional<std::array<double, 3>>, kBodyLandmarks.size()>>& others,
                                         const TriangulationOptions& o) {
  std::vector<double> errors;
  const size_t n = rec.frames.size();
  for (size_t k = 0; k < n; ++k) {
    const int64_t kc = static_cast<int64_t>(k) + shift;
    if (kc < 0 || kc >= static_cast<int64_t>(tracks[c].frames.size()) || !tracks[c].frames[static_cast<size_t>(kc)]) continue;
    for (size_t b = 0; b < kBodyLandmarks.size(); ++b) {
      const auto& l = (*tracks[c].frames[static_cast<size_t>(kc)])[static_cast<size_t>(kBodyLandmarks[b])];
      if (!others[k][b] || l.visibility < o.min_visibility) continue;
      const auto q = project(rec.cameras[c].camera, *others[k][b]);
      if (q) errors.push_back(std::hypot((*q)[0] - l.x, (*q)[1] - l.y) / rec.cameras[c].scale);
    }
  }
  return {cli::percentile(errors, 0.5), errors.size()};
}

}  // namespace

std::vector<size_t> fix_left_right(const Recording& rec, std::vector<CameraTrack>& tracks, const TriangulationOptions& o) {
  const size_t cams = std::min(rec.cameras.size(), kMaxTriangulatedCameras);
  std::vector<size_t> swaps(cams, 0);
  if (cams < 3) return swaps;  // two views cannot outvote each other
  // Left/right landmark pairs of the arms (shoulder to thumb) and the legs (hip to toes).
  static const std::vector<std::pair<int, int>> groups[2] = {
      {{11, 12}, {13, 14}, {15, 16}, {17, 18}, {19, 20}, {21, 22}},
      {{23, 24}, {25, 26}, {27, 28}, {29, 30}, {31, 32}}};
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t c = 0; c < cams; ++c) {
      for (size_t k = 0; k < rec.frames.size(); ++k) {
        auto& f = tracks[c].frames[k];
        if (!f) continue;
        for (const auto& group : groups) {
          std::vector<double> as_is, swapped;
          for (const auto& [a, b] : group) {
            const auto pa = fit_point(observations(tracks, {}, k, a, o, static_cast<int>(c)), rec.cameras, o).point;
            const auto pb = fit_point(observations(tracks, {}, k, b, o, static_cast<int>(c)), rec.cameras, o).point;
            if (!pa || !pb) continue;
            const auto qa = project(rec.cameras[c].camera, *pa), qb = project(rec.cameras[c].camera, *pb);
            const auto& la = (*f)[static_cast<size_t>(a)];
            const auto& lb = (*f)[static_cast<size_t>(b)];
            if (!qa || !qb || la.visibility < o.min_visibility || lb.visibility < o.min_visibility) continue;
            const double s = rec.cameras[c].scale;
            as_is.push_back((std::hypot((*qa)[0] - la.x, (*qa)[1] - la.y) + std::hypot((*qb)[0] - lb.x, (*qb)[1] - lb.y)) / (2 * s));
            swapped.push_back((std::hypot((*qa)[0] - lb.x, (*qa)[1] - lb.y) + std::hypot((*qb)[0] - la.x, (*qb)[1] - la.y)) / (2 * s));
          }
          if (as_is.size() < 2) continue;
          const double e = cli::percentile(as_is, 0.5), es = cli::percentile(swapped, 0.5);
          if (e > 10 && es < 0.6 * e) {
            for (const auto& [a, b] : group) std::swap((*f)[static_cast<size_t>(a)], (*f)[static_cast<size_t>(b)]);
            ++swaps[c];
          }
        }
      }
    }
  }
  return swaps;
}

std::vector<OffsetEstimate> estimate_offsets(const Recording& rec, const std::vector<CameraTrack>& tracks, int range, const TriangulationOptions& o) {
  std::vector<OffsetEstimate> out;
  const size_t cams = std::min(rec.cameras.size(), kMaxTriangulatedCameras);
  if (cams < 3) return out;
  const size_t n = rec.frames.size();
  std::vector<int> shifts(cams, 0);
  std::vector<bool> settled(cams, false);
  std::vector<double> latest_zero(cams, 0);
  out.resize(cams);
  // Greedily: the camera whose best shift helps most is settled first, and the others are judged
  // again against it — one camera out of sync spoils the points the others are judged against.
  for (size_t round = 0; round < cams; ++round) {
    double best_gain = 0;
    size_t best_c = cams;
    for (size_t c = 0; c < cams; ++c) {
      if (settled[c]) continue;
      std::vector<std::array<std::optional<std::array<double, 3>>, kBodyLandmarks.size()>> others(n);
      for (size_t k = 0; k < n; ++k) {
        for (size_t b = 0; b < kBodyLandmarks.size(); ++b) {
          others[k][b] = fit_point(observations(tracks, shifts, k, kBodyLandmarks[b], o, static_cast<int>(c)), rec.cameras, o).point;
        }
      }
      OffsetEstimate e;
      e.camera = rec.cameras[c].id;
      double best = 1e300;
      for (int d = -range; d <= range; ++d) {
        const auto [m, count] = against_others(rec, tracks, c, d, others, o);
        if (count < 16) continue;  // too little overlap says nothing
        if (d == 0) e.error_at_zero = m;
        if (m < best) {
          best = m;
          e.best = d;
          e.error_at_best = m;
          e.samples = count;
        }
      }
      latest_zero[c] = e.error_at_zero;
      const double zero_at_start = round == 0 ? e.error_at_zero : out[c].error_at_zero;
      out[c] = e;
      out[c].error_at_zero = zero_at_start;  // reported: against the cameras as imported
      const double gain = e.best != 0 && e.error_at_zero > 0 ? 1 - e.error_at_best / e.error_at_zero : 0;
      if (gain > best_gain) {
        best_gain = gain;
        best_c = c;
      }
    }
    // A shift that improves the agreement by less than a quarter is noise.
    if (best_c == cams || best_gain < 0.25) break;
    shifts[best_c] = out[best_c].best;
    settled[best_c] = true;
  }
  for (size_t c = 0; c < cams; ++c) {
    if (!settled[c]) out[c].best = 0, out[c].error_at_best = latest_zero[c];
  }
  return out;
}

}  // namespace splatcast::train
