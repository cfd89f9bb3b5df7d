// Pictures of what a trained model does and why: a side-by-side of models on one view with their
// error maps, maps of the per-Gaussian pose-dependent colour (what variance pruning ranks) and of
// the error attributed to each local component, and the plot of the sensitivity sweeps.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "splatcast/core/image.h"
#include "splatcast/core/result.h"
#include "splatcast/train/capture.h"

namespace splatcast::train {

/// Drawing primitives for the report images (clipped at the edges).
void set_pixel(core::ImageRGB8& image, int x, int y, std::array<uint8_t, 3> color);
void draw_line(core::ImageRGB8& image, int x0, int y0, int x1, int y1, std::array<uint8_t, 3> color);
core::ImageRGB8 blank_image(int width, int height, std::array<uint8_t, 3> color = {255, 255, 255});

/// |ground truth − render| × 4 per channel, clamped at 255: the error maps of eval and figure.
core::ImageRGB8 error_x4(const core::ImageRGB8& truth, const core::ImageRGB8& render);
/// PSNR over the pixels whose mask is above 127 (8-bit units, capped at 99 dB; 0 when none is).
double subject_psnr(const core::ImageRGB8& truth, const core::ImageRGB8& render, const core::ImageRGB8& mask);

/// A 3x5-pixel bitmap font, scaled: upper-case letters, digits and " .,:;-+=%()/|" (lower case is
/// drawn as upper case; other characters as blanks). Text is clipped at the image's edges.
void draw_text(core::ImageRGB8& image, int x, int y, const std::string& text, std::array<uint8_t, 3> color, int scale = 2);
/// Width in pixels of `text` drawn at `scale`.
int text_width(const std::string& text, int scale = 2);

struct ComparisonOptions {
  std::string camera;                // empty: the first training camera
  long frame = -1;                   // frame index; -1: the middle held-out frame (a held-out pose)
  std::vector<std::string> labels;   // per model; empty: the file stems
  // Per model, the capture's frames posed as that model was trained (train --poses-out, read by
  // with_poses_from); a model without one (or an empty vector) is posed by the capture.
  std::vector<std::vector<core::PoseParams>> poses;
};

/// Ground truth and every model on one view (top row), the mask and each model's |error| x 4
/// (bottom row), each column labelled with its full-image and subject PSNR. Renders with the CPU
/// reference decoder and rasterizer, as evaluation does.
core::Status write_comparison(const Capture& capture, const std::vector<std::filesystem::path>& models, const ComparisonOptions& options,
                              const std::filesystem::path& png);

struct ComponentError {
  uint32_t component = 0;
  size_t gaussians = 0;
  double weight = 0;   // Σ over the views' pixels of the component's blending weight
  double mse = 0;      // weighted mean squared error (8-bit units) of the pixels it covers
  std::array<double, 3> centre{};  // mean canonical position of its Gaussians, metres
};

struct InspectResult {
  size_t gaussians = 0, frames = 0, views = 0;
  size_t kept_color = 0;                  // Gaussians with a colour blendshape row (K_c)
  double color_variance_total = 0;        // Σ over Gaussians of the colour's variance over the frames
  // (fraction of Gaussians, share of Σ they hold), the Gaussians ranked by variance: on an
  // unpruned model, what variance pruning to that fraction would keep (a pruned model's other
  // Gaussians have no colour corrective, so its kept fraction holds all of it).
  std::vector<std::pair<double, double>> variance_share;
  std::vector<ComponentError> components; // sorted by mse, worst first
};

/// Decodes the model over (a subsample of) the training frames and measures each Gaussian's
/// colour variance — the pose-dependent colour that the corrective carries and that variance
/// pruning ranks — and how concentrated it is; attributes the error on held-out poses to the
/// local components by their blending weights (three components per render, one per channel,
/// on black). Writes into `out_dir`: variance.png (render | colour standard deviation as heat),
/// component_error.png (|error| x 4 | Gaussians coloured by their component's RMSE as heat) and
/// component_error.csv.
core::Result<InspectResult> inspect(const Capture& capture, const std::filesystem::path& model, const std::filesystem::path& out_dir,
                                    size_t max_frames = 48, size_t max_views = 4);

/// The sweeps' plot: one panel per sweep (the `sweep` column of the CSV that bench/bench_sweep.sh
/// writes), held-out-pose PSNR in blue on the left axis and model MB in red on the right, against
/// the swept value.
core::Status plot_sweeps(const std::filesystem::path& csv, const std::filesystem::path& png);

}  // namespace splatcast::train
