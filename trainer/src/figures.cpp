// Report pictures: the comparison of models on one view, the corrective-variance and
// per-component-error maps, and the sweeps' plot (declared in figures.h).
#include "splatcast/train/figures.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>

#include "splatcast/core/decoder.h"
#include "splatcast/core/half.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/rasterizer.h"

namespace splatcast::train {

void set_pixel(core::ImageRGB8& img, int x, int y, std::array<uint8_t, 3> c) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
  uint8_t* p = &img.pixels[(static_cast<size_t>(y) * static_cast<size_t>(img.width) + static_cast<size_t>(x)) * 3];
  p[0] = c[0];
  p[1] = c[1];
  p[2] = c[2];
}

void draw_line(core::ImageRGB8& img, int x0, int y0, int x1, int y1, std::array<uint8_t, 3> c) {
  const int steps = std::max(std::abs(x1 - x0), std::abs(y1 - y0)) + 1;
  for (int s = 0; s <= steps; ++s) set_pixel(img, x0 + (x1 - x0) * s / steps, y0 + (y1 - y0) * s / steps, c);
}

core::ImageRGB8 blank_image(int w, int h, std::array<uint8_t, 3> c) {
  core::ImageRGB8 img;
  img.width = w;
  img.height = h;
  img.pixels.resize(static_cast<size_t>(w) * static_cast<size_t>(h) * 3);
  for (size_t i = 0; i < img.pixels.size(); i += 3) {
    img.pixels[i] = c[0];
    img.pixels[i + 1] = c[1];
    img.pixels[i + 2] = c[2];
  }
  return img;
}

core::ImageRGB8 error_x4(const core::ImageRGB8& gt, const core::ImageRGB8& out) {
  core::ImageRGB8 err = out;
  for (size_t i = 0; i < err.pixels.size(); ++i) err.pixels[i] = static_cast<uint8_t>(std::min(255, 4 * std::abs(int{gt.pixels[i]} - int{out.pixels[i]})));
  return err;
}

double subject_psnr(const core::ImageRGB8& gt, const core::ImageRGB8& out, const core::ImageRGB8& mask) {
  double se = 0;
  size_t covered = 0;
  for (size_t p = 0; p < mask.pixels.size() / 3; ++p) {
    if (mask.pixels[3 * p] <= 127) continue;
    ++covered;
    for (size_t ch = 0; ch < 3; ++ch) {
      const double d = static_cast<double>(gt.pixels[3 * p + ch]) - static_cast<double>(out.pixels[3 * p + ch]);
      se += d * d;
    }
  }
  if (covered == 0) return 0;
  const double mse = se / (3.0 * static_cast<double>(covered));
  return mse > 0 ? std::min(10 * std::log10(255.0 * 255.0 / mse), 99.0) : 99.0;
}

namespace {

using core::make_error;
using Rgb = std::array<uint8_t, 3>;

// 3x5 glyphs, rows top to bottom, 'X' lit.
const std::map<char, const char*>& glyphs() {
  static const std::map<char, const char*> g = {
      {'0', "XXXX.XX.XX.XXXX"}, {'1', ".X.XX..X..X.XXX"}, {'2', "XXX..XXXXX..XXX"}, {'3', "XXX..X.XX..XXXX"},
      {'4', "X.XX.XXXX..X..X"}, {'5', "XXXX..XXX..XXXX"}, {'6', "XXXX..XXXX.XXXX"}, {'7', "XXX..X..X.X..X."},
      {'8', "XXXX.XXXXX.XXXX"}, {'9', "XXXX.XXXX..XXXX"}, {'A', ".X.X.XXXXX.XX.X"}, {'B', "XX.X.XXX.X.XXX."},
      {'C', ".XXX..X..X...XX"}, {'D', "XX.X.XX.XX.XXX."}, {'E', "XXXX..XX.X..XXX"}, {'F', "XXXX..XX.X..X.."},
      {'G', ".XXX..X.XX.X.XX"}, {'H', "X.XX.XXXXX.XX.X"}, {'I', "XXX.X..X..X.XXX"}, {'J', "..X..X..XX.X.X."},
      {'K', "X.XX.XXX.X.XX.X"}, {'L', "X..X..X..X..XXX"}, {'M', "X.XXXXXXXX.XX.X"}, {'N', "XX.X.XX.XX.XX.X"},
      {'O', ".X.X.XX.XX.X.X."}, {'P', "XX.X.XXX.X..X.."}, {'Q', ".X.X.XX.XXX..XX"}, {'R', "XX.X.XXX.X.XX.X"},
      {'S', ".XXX...X...XXX."}, {'T', "XXX.X..X..X..X."}, {'U', "X.XX.XX.XX.XXXX"}, {'V', "X.XX.XX.XX.X.X."},
      {'W', "X.XX.XXXXXXXX.X"}, {'X', "X.XX.X.X.X.XX.X"}, {'Y', "X.XX.X.X..X..X."}, {'Z', "XXX..X.X.X..XXX"},
      {'.', ".............X."}, {',', "..........X.X.."}, {':', "....X.....X...."}, {';', "....X.....X.X.."},
      {'-', "......XXX......"}, {'+', "....X.XXX.X...."}, {'=', "...XXX...XXX..."}, {'%', "X.X..X.X.X..X.X"},
      {'(', ".X.X..X..X...X."}, {')', ".X...X..X..X.X."}, {'/', "..X..X.X.X..X.."}, {'|', ".X..X..X..X..X."},
  };
  return g;
}

void fill_rect(core::ImageRGB8& img, int x, int y, int w, int h, Rgb c) {
  for (int j = y; j < y + h; ++j) {
    for (int i = x; i < x + w; ++i) set_pixel(img, i, j, c);
  }
}

void paste(core::ImageRGB8& dst, const core::ImageRGB8& src, int x, int y) {
  for (int j = 0; j < src.height; ++j) {
    for (int i = 0; i < src.width; ++i) {
      const uint8_t* p = &src.pixels[(static_cast<size_t>(j) * static_cast<size_t>(src.width) + static_cast<size_t>(i)) * 3];
      set_pixel(dst, x + i, y + j, {p[0], p[1], p[2]});
    }
  }
}

// Heat colours for t in [0, 1]: dark blue, purple, orange, pale yellow.
std::array<float, 3> heat(double t) {
  static const std::array<std::array<float, 3>, 4> stops = {{{0.05f, 0.05f, 0.3f}, {0.6f, 0.1f, 0.6f}, {1.0f, 0.45f, 0.05f}, {1.0f, 1.0f, 0.6f}}};
  t = std::clamp(t, 0.0, 1.0) * 3.0;
  const size_t i = std::min<size_t>(2, static_cast<size_t>(t));
  const float f = static_cast<float>(t - static_cast<double>(i));
  return {stops[i][0] + f * (stops[i + 1][0] - stops[i][0]), stops[i][1] + f * (stops[i + 1][1] - stops[i][1]),
          stops[i][2] + f * (stops[i + 1][2] - stops[i][2])};
}

// A heat bar with its range written under it.
core::ImageRGB8 heat_legend(int width, const std::string& low, const std::string& high) {
  core::ImageRGB8 img = blank_image(width, 24);
  for (int x = 0; x < width; ++x) {
    const auto c = heat(static_cast<double>(x) / std::max(1, width - 1));
    for (int y = 0; y < 8; ++y) set_pixel(img, x, y, {core::to_u8(c[0]), core::to_u8(c[1]), core::to_u8(c[2])});
  }
  draw_text(img, 0, 12, low, {0, 0, 0});
  draw_text(img, width - text_width(high), 12, high, {0, 0, 0});
  return img;
}

// Rows of tiles side by side, a label over each column; each row as tall as its tallest tile.
core::ImageRGB8 grid(const std::vector<std::vector<const core::ImageRGB8*>>& rows, const std::vector<std::string>& labels) {
  const int label_h = 16, pad = 4;
  int tw = 0;
  size_t cols = 0;
  std::vector<int> heights(rows.size(), 0);
  for (size_t r = 0; r < rows.size(); ++r) {
    cols = std::max(cols, rows[r].size());
    for (const auto* t : rows[r]) {
      if (t) {
        tw = std::max(tw, t->width);
        heights[r] = std::max(heights[r], t->height);
      }
    }
  }
  const int w = static_cast<int>(cols) * (tw + pad) + pad;
  int h = label_h + pad;
  for (int rh : heights) h += rh + pad;
  core::ImageRGB8 img = blank_image(w, h);
  int scale = 2;  // 1 when a label does not fit over its column
  for (const auto& l : labels) scale = text_width(l, 2) > tw + pad ? 1 : scale;
  for (size_t c = 0; c < labels.size() && c < cols; ++c) draw_text(img, pad + static_cast<int>(c) * (tw + pad), 4, labels[c], {0, 0, 0}, scale);
  int y = label_h;
  for (size_t r = 0; r < rows.size(); ++r) {
    for (size_t c = 0; c < rows[r].size(); ++c) {
      if (rows[r][c]) paste(img, *rows[r][c], pad + static_cast<int>(c) * (tw + pad), y);
    }
    y += heights[r] + pad;
  }
  return img;
}

core::Result<size_t> camera_index(const Capture& capture, const std::string& id) {
  if (id.empty()) {
    const auto cams = capture.training_cameras();
    if (cams.empty()) return make_error("{}: no training cameras", capture.dir.string());
    return cams.front();
  }
  for (size_t c = 0; c < capture.cameras.size(); ++c) {
    if (capture.cameras[c].id == id) return c;
  }
  return make_error(core::ErrorCode::kInvalidArgument, "camera '{}' is not in {}", id, capture.dir.string());
}

core::Result<size_t> frame_position(const Capture& capture, long index) {
  if (index < 0) {
    const auto held = capture.held_out_frame_list();
    if (held.empty()) return make_error("{}: no held-out frames (pass --frame)", capture.dir.string());
    return held[held.size() / 2];
  }
  for (size_t f = 0; f < capture.frames.size(); ++f) {
    if (capture.frames[f].index == static_cast<uint32_t>(index)) return f;
  }
  return make_error(core::ErrorCode::kInvalidArgument, "frame {} is not in {}", index, capture.dir.string());
}

std::string fixed(double v, int digits) { return fmt::format("{:.{}f}", v, digits); }

}  // namespace

int text_width(const std::string& text, int scale) { return static_cast<int>(text.size()) * 4 * scale; }

void draw_text(core::ImageRGB8& image, int x, int y, const std::string& text, std::array<uint8_t, 3> color, int scale) {
  const auto& g = glyphs();
  for (size_t i = 0; i < text.size(); ++i) {
    const char ch = static_cast<char>(std::toupper(static_cast<unsigned char>(text[i])));
    const auto it = g.find(ch);
    if (it == g.end()) continue;
    const int gx = x + static_cast<int>(i) * 4 * scale;
    for (int r = 0; r < 5; ++r) {
      for (int c = 0; c < 3; ++c) {
        if (it->second[r * 3 + c] == 'X') fill_rect(image, gx + c * scale, y + r * scale, scale, scale, color);
      }
    }
  }
}

core::Status write_comparison(const Capture& capture, const std::vector<std::filesystem::path>& models, const ComparisonOptions& options,
                              const std::filesystem::path& png) {
  if (models.empty()) return make_error(core::ErrorCode::kInvalidArgument, "comparison: no models");
  auto c = camera_index(capture, options.camera);
  if (!c) return c.error();
  auto f = frame_position(capture, options.frame);
  if (!f) return f.error();
  const auto& cam = capture.cameras[*c];
  const auto& frame = capture.frames[*f];
  auto gt = core::read_png(capture.image_path(cam.id, frame.index));
  if (!gt) return gt.error();
  auto mask = core::read_png(capture.mask_path(cam.id, frame.index));
  if (!mask) return mask.error();
  std::vector<core::ImageRGB8> renders, errors;
  std::vector<std::string> labels = {capture.held_out_frames.count(frame.index) ? "GROUND TRUTH (HELD-OUT POSE)" : "GROUND TRUTH"};
  for (size_t m = 0; m < models.size(); ++m) {
    auto model = core::ModelReader::open(models[m]);
    if (!model) return model.error();
    core::Decoder decoder(*model);
    core::Rasterizer raster;
    core::GaussianCloud cloud;
    const bool own = m < options.poses.size() && options.poses[m].size() == capture.frames.size();
    decoder.decode(own ? options.poses[m][*f] : frame.pose, cloud);
    core::ImageF img;
    raster.render(cloud, cam.camera, {capture.background}, img);
    renders.push_back(core::to_rgb8(img));
    errors.push_back(error_x4(*gt, renders.back()));
    const std::string name = m < options.labels.size() ? options.labels[m] : models[m].stem().string();
    labels.push_back(fmt::format("{} {} / {} DB", name, fixed(core::psnr(*gt, renders.back()), 2), fixed(subject_psnr(*gt, renders.back(), *mask), 2)));
  }
  std::vector<const core::ImageRGB8*> top = {&*gt}, bottom = {&*mask};
  for (size_t m = 0; m < models.size(); ++m) {
    top.push_back(&renders[m]);
    bottom.push_back(&errors[m]);
  }
  core::ImageRGB8 fig = grid({top, bottom}, labels);
  // The footer says what the numbers and the bottom row are.
  core::ImageRGB8 out = blank_image(fig.width, fig.height + 18);
  paste(out, fig, 0, 0);
  const std::string footer = fmt::format("CAMERA {} FRAME {}. PSNR: FULL IMAGE / SUBJECT. BOTTOM: MASK, ERROR X 4", cam.id, frame.index);
  draw_text(out, 4, fig.height + 2, footer, {60, 60, 60}, text_width(footer, 2) + 8 > out.width ? 1 : 2);
  std::filesystem::create_directories(std::filesystem::absolute(png).parent_path());
  return core::write_png(png, out);
}

core::Result<InspectResult> inspect(const Capture& capture, const std::filesystem::path& model_file, const std::filesystem::path& out_dir,
                                    size_t max_frames, size_t max_views) {
  auto model = core::ModelReader::open(model_file);
  if (!model) return model.error();
  const core::ModelTensors& t = model->tensors();
  const size_t n = model->counts().num_gaussians, G = model->counts().num_components;
  core::Decoder decoder(*model);
  core::Rasterizer raster;
  core::GaussianCloud cloud;
  InspectResult r;
  r.gaussians = n;
  r.kept_color = model->counts().kept_color;

  // Colour over the training frames: Welford's mean and variance per Gaussian and channel.
  const auto train_frames = capture.training_frames();
  if (train_frames.empty()) return make_error("{}: no training frames", capture.dir.string());
  const size_t step = std::max<size_t>(1, train_frames.size() / std::max<size_t>(1, max_frames));
  std::vector<double> mean(3 * n, 0.0), m2(3 * n, 0.0);
  for (size_t i = 0; i < train_frames.size(); i += step) {
    decoder.decode(capture.frames[train_frames[i]].pose, cloud);
    ++r.frames;
    const double inv = 1.0 / static_cast<double>(r.frames);
    for (size_t k = 0; k < 3 * n; ++k) {
      const double x = cloud.color[k], d = x - mean[k];
      mean[k] += d * inv;
      m2[k] += d * (x - mean[k]);
    }
  }
  std::vector<double> var(n);
  for (size_t k = 0; k < n; ++k) var[k] = (m2[3 * k] + m2[3 * k + 1] + m2[3 * k + 2]) / static_cast<double>(r.frames);
  r.color_variance_total = std::accumulate(var.begin(), var.end(), 0.0);
  std::vector<double> sorted = var;
  std::sort(sorted.begin(), sorted.end(), std::greater<>());
  double running = 0;
  const std::vector<double> fractions = {0.01, 0.02, 0.05, 0.10, 0.20, 0.50};
  size_t next = 0;
  for (size_t k = 0; k < n && next < fractions.size(); ++k) {
    running += sorted[k];
    if (static_cast<double>(k + 1) >= fractions[next] * static_cast<double>(n)) {
      r.variance_share.emplace_back(fractions[next], r.color_variance_total > 0 ? running / r.color_variance_total : 0);
      ++next;
    }
  }

  // Error on held-out poses, attributed to components by their blending weights.
  auto cams = capture.training_cameras();
  auto held = capture.held_out_frame_list();
  if (held.empty()) held = train_frames;
  std::vector<std::pair<size_t, size_t>> views;  // (camera, frame)
  for (size_t v = 0; v < max_views; ++v) {
    if (cams.empty()) break;
    views.emplace_back(cams[(v * cams.size()) / max_views], held[(v * held.size()) / max_views + held.size() / (2 * max_views)]);
  }
  std::vector<double> weight(G, 0.0), werr(G, 0.0);
  core::GaussianCloud tinted;
  core::ImageRGB8 first_error, first_render, first_gt;
  core::GaussianCloud first_cloud;  // the maps are drawn on the first view's pose
  for (const auto& [c, f] : views) {
    const auto& cam = capture.cameras[c];
    auto gt = core::read_png(capture.image_path(cam.id, capture.frames[f].index));
    if (!gt) return gt.error();
    decoder.decode(capture.frames[f].pose, cloud);
    core::ImageF img;
    raster.render(cloud, cam.camera, {capture.background}, img);
    const core::ImageRGB8 out = core::to_rgb8(img);
    std::vector<double> sq(static_cast<size_t>(out.width) * static_cast<size_t>(out.height));
    for (size_t p = 0; p < sq.size(); ++p) {
      double s = 0;
      for (size_t ch = 0; ch < 3; ++ch) {
        const double d = static_cast<double>(gt->pixels[3 * p + ch]) - static_cast<double>(out.pixels[3 * p + ch]);
        s += d * d;
      }
      sq[p] = s / 3.0;
    }
    if (r.views == 0) {
      first_error = error_x4(*gt, out);
      first_render = out;
      first_gt = *gt;
      first_cloud = cloud;
    }
    ++r.views;
    tinted = cloud;
    for (size_t g0 = 0; g0 < G; g0 += 3) {
      for (size_t k = 0; k < n; ++k) {
        const size_t d = size_t{t.component[k]} - g0;  // wraps for components below g0
        for (size_t ch = 0; ch < 3; ++ch) tinted.color[3 * k + ch] = d == ch ? 1.0f : 0.0f;
      }
      raster.render(tinted, cam.camera, {{0, 0, 0}}, img);
      for (size_t ch = 0; ch < 3 && g0 + ch < G; ++ch) {
        double w = 0, e = 0;
        for (size_t p = 0; p < sq.size(); ++p) {
          const double a = img.rgb[3 * p + ch];
          w += a;
          e += a * sq[p];
        }
        weight[g0 + ch] += w;
        werr[g0 + ch] += e;
      }
    }
  }
  std::vector<size_t> members(G, 0);
  std::vector<std::array<double, 3>> centre(G, {0, 0, 0});
  for (size_t k = 0; k < n; ++k) {
    const size_t g = t.component[k];
    ++members[g];
    for (size_t a = 0; a < 3; ++a) centre[g][a] += core::half_to_float(t.position[3 * k + a]);
  }
  for (size_t g = 0; g < G; ++g) {
    ComponentError ce;
    ce.component = static_cast<uint32_t>(g);
    ce.gaussians = members[g];
    ce.weight = weight[g];
    ce.mse = weight[g] > 0 ? werr[g] / weight[g] : 0;
    for (size_t a = 0; a < 3; ++a) ce.centre[a] = members[g] ? centre[g][a] / static_cast<double>(members[g]) : 0;
    r.components.push_back(ce);
  }
  std::sort(r.components.begin(), r.components.end(), [](const ComponentError& a, const ComponentError& b) { return a.mse > b.mse; });

  if (out_dir.empty() || views.empty()) return r;
  std::filesystem::create_directories(out_dir);
  const auto& cam0 = capture.cameras[views.front().first];
  core::ImageF img;
  // Colour standard deviation as heat, scaled to the 99th percentile so that a few outliers do not
  // wash the map out.
  const double top = std::sqrt(std::max(1e-12, sorted[std::min(n - 1, n / 100)]));
  tinted = first_cloud;
  for (size_t k = 0; k < n; ++k) {
    const auto h = heat(std::sqrt(var[k]) / top);
    for (size_t ch = 0; ch < 3; ++ch) tinted.color[3 * k + ch] = h[ch];
  }
  raster.render(tinted, cam0.camera, {{1, 1, 1}}, img);
  const core::ImageRGB8 var_map = core::to_rgb8(img);
  const core::ImageRGB8 legend_v = heat_legend(var_map.width, "0", fixed(top, 3));
  core::ImageRGB8 fig = grid({{&first_gt, &first_render, &var_map}, {nullptr, nullptr, &legend_v}},
                             {"GROUND TRUTH", "RENDER", "COLOUR STD"});
  if (auto s = core::write_png(out_dir / "variance.png", fig); !s) return s.error();
  // Component RMSE as heat.
  double worst = 0;
  for (const auto& ce : r.components) worst = std::max(worst, std::sqrt(ce.mse));
  std::vector<double> rmse(G, 0);
  for (const auto& ce : r.components) rmse[ce.component] = std::sqrt(ce.mse);
  for (size_t k = 0; k < n; ++k) {
    const auto h = heat(worst > 0 ? rmse[t.component[k]] / worst : 0);
    for (size_t ch = 0; ch < 3; ++ch) tinted.color[3 * k + ch] = h[ch];
  }
  raster.render(tinted, cam0.camera, {{1, 1, 1}}, img);
  const core::ImageRGB8 comp_map = core::to_rgb8(img);
  const core::ImageRGB8 legend_c = heat_legend(comp_map.width, "0", fixed(worst, 1));
  fig = grid({{&first_gt, &first_error, &comp_map}, {nullptr, nullptr, &legend_c}}, {"GROUND TRUTH", "ERROR X 4", "COMPONENT RMSE"});
  if (auto s = core::write_png(out_dir / "component_error.png", fig); !s) return s.error();
  std::ofstream csv(out_dir / "component_error.csv");
  csv << "component,gaussians,weight,rmse,x,y,z\n";
  for (const auto& ce : r.components) {
    csv << fmt::format("{},{},{:.1f},{:.3f},{:.3f},{:.3f},{:.3f}\n", ce.component, ce.gaussians, ce.weight, std::sqrt(ce.mse), ce.centre[0],
                       ce.centre[1], ce.centre[2]);
  }
  if (!csv) return make_error("{}: cannot write", (out_dir / "component_error.csv").string());
  return r;
}

core::Status plot_sweeps(const std::filesystem::path& csv_path, const std::filesystem::path& png) {
  std::ifstream in(csv_path);
  if (!in) return make_error(core::ErrorCode::kNotFound, "{}: cannot open", csv_path.string());
  std::string line;
  if (!std::getline(in, line)) return make_error("{}: empty", csv_path.string());
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
    return out;
  };
  const auto header = split(line);
  auto column = [&](const char* name) -> long {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : it - header.begin();
  };
  const long c_sweep = column("sweep"), c_value = column("value"), c_psnr = column("psnr_pose"), c_mb = column("model_mb");
  if (c_sweep < 0 || c_value < 0 || c_psnr < 0 || c_mb < 0) {
    return make_error(core::ErrorCode::kInvalidArgument, "{}: needs the columns sweep, value, psnr_pose, model_mb", csv_path.string());
  }
  struct Point {
    std::string value;
    double psnr, mb;
  };
  std::vector<std::pair<std::string, std::vector<Point>>> sweeps;
  for (size_t row = 2; std::getline(in, line); ++row) {
    if (line.empty()) continue;
    const auto cells = split(line);
    const auto need = static_cast<size_t>(std::max({c_sweep, c_value, c_psnr, c_mb}));
    if (cells.size() <= need) return make_error(core::ErrorCode::kInvalidArgument, "{}:{}: too few columns", csv_path.string(), row);
    Point p;
    p.value = cells[static_cast<size_t>(c_value)];
    try {
      p.psnr = std::stod(cells[static_cast<size_t>(c_psnr)]);
      p.mb = std::stod(cells[static_cast<size_t>(c_mb)]);
    } catch (const std::exception&) {
      return make_error(core::ErrorCode::kInvalidArgument, "{}:{}: psnr_pose and model_mb must be numbers", csv_path.string(), row);
    }
    const std::string& name = cells[static_cast<size_t>(c_sweep)];
    auto it = std::find_if(sweeps.begin(), sweeps.end(), [&](const auto& s) { return s.first == name; });
    if (it == sweeps.end()) {
      sweeps.emplace_back(name, std::vector<Point>{});
      it = sweeps.end() - 1;
    }
    it->second.push_back(p);
  }
  if (sweeps.empty()) return make_error(core::ErrorCode::kInvalidArgument, "{}: no rows", csv_path.string());
  const std::map<std::string, std::string> titles = {{"K", "KEPT ROWS K (% OF GAUSSIANS)"}, {"G", "COMPONENTS G"}, {"B", "BLENDSHAPE SIZE B"}};
  const int pw = 400, ph = 300;
  core::ImageRGB8 img = blank_image(pw * static_cast<int>(sweeps.size()), ph + 24);
  const Rgb blue = {40, 90, 200}, red = {200, 40, 40}, black = {0, 0, 0}, grey = {200, 200, 200};
  for (size_t s = 0; s < sweeps.size(); ++s) {
    const auto& pts = sweeps[s].second;
    const int ox = static_cast<int>(s) * pw, left = ox + 56, right = ox + pw - 56, top = 30, bottom = ph - 36;
    const auto title = titles.count(sweeps[s].first) ? titles.at(sweeps[s].first) : sweeps[s].first;
    draw_text(img, ox + (pw - text_width(title)) / 2, 8, title, black);
    double plo = 1e9, phi = -1e9, mhi = 0;
    for (const auto& p : pts) {
      plo = std::min(plo, p.psnr);
      phi = std::max(phi, p.psnr);
      mhi = std::max(mhi, p.mb);
    }
    plo -= 0.1;
    phi += 0.1;
    mhi *= 1.1;
    for (int y = top; y <= bottom; ++y) {
      set_pixel(img, left, y, black);
      set_pixel(img, right, y, black);
    }
    draw_line(img, left, bottom, right, bottom, black);
    for (int k = 0; k <= 4; ++k) {  // grid and tick labels: PSNR left (blue), MB right (red)
      const int y = bottom - (bottom - top) * k / 4;
      for (int x = left + 2; x < right; x += 4) set_pixel(img, x, y, grey);
      const std::string pl = fixed(plo + (phi - plo) * k / 4, 2), ml = fixed(mhi * k / 4, 1);
      draw_text(img, left - 4 - text_width(pl), y - 5, pl, blue);
      draw_text(img, right + 4, y - 5, ml, red);
    }
    const size_t m = pts.size();
    auto px = [&](size_t i) { return m == 1 ? (left + right) / 2 : left + 16 + static_cast<int>((right - left - 32) * i / (m - 1)); };
    auto py = [&](double v, double lo, double hi) { return bottom - static_cast<int>((bottom - top) * (v - lo) / std::max(1e-9, hi - lo)); };
    for (size_t i = 0; i < m; ++i) {
      const std::string label = pts[i].value + (sweeps[s].first == "K" ? "%" : "");
      draw_text(img, px(i) - text_width(label) / 2, bottom + 6, label, black);
      const int yp = py(pts[i].psnr, plo, phi), ym = py(pts[i].mb, 0, mhi);
      fill_rect(img, px(i) - 3, yp - 3, 7, 7, blue);
      fill_rect(img, px(i) - 2, ym - 2, 5, 5, red);
      if (i > 0) {
        draw_line(img, px(i - 1), py(pts[i - 1].psnr, plo, phi), px(i), yp, blue);
        draw_line(img, px(i - 1), py(pts[i - 1].mb, 0, mhi), px(i), ym, red);
      }
    }
  }
  const std::string legend = "BLUE (LEFT): PSNR ON HELD-OUT POSES, DB    RED (RIGHT): MODEL MB";
  draw_text(img, (img.width - text_width(legend)) / 2, ph + 4, legend, black);
  std::filesystem::create_directories(std::filesystem::absolute(png).parent_path());
  return core::write_png(png, img);
}

}  // namespace splatcast::train
