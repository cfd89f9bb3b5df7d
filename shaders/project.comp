#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 4: projection, culling, radius and tiles touched — the CPU's project_gaussian, op for op.
// With quads: one key per visible splat, and the visible depth range.
#include "raster_common.glsl"

WORKGROUP_PROJECT
shared uint s_depth_min, s_depth_max;

void project(uint i);

void main() {
  // Quads: the visible range of camera Z (for the depth key), reduced in the workgroup first so
  // that only one atomic per workgroup reaches the counters.
  if (params.quads != 0u) {
    if (gl_LocalInvocationIndex == 0u) {
      s_depth_min = 0xffffffffu;
      s_depth_max = 0u;
    }
    barrier();
  }
  const uint i = gl_GlobalInvocationID.x;
  if (i < params.num_gaussians) project(i);
  if (params.quads != 0u) {
    barrier();
    if (gl_LocalInvocationIndex == 0u && s_depth_max != 0u) {
      atomicMin(counters.depth_min, s_depth_min);
      atomicMax(counters.depth_max, s_depth_max);
    }
  }
}

void project(uint i) {
  ProjectedSplat s;
  s.tiles = 0u;
  s.pad0 = 0u;
  const DecodedGaussian g = gaussians[i];
  offsets[i] = 0u;
  splats[i].tiles = 0u;
  const float opacity = g.opacity;
  if (!(opacity >= MIN_ALPHA)) return;
  const float x = params.rotation[0] * g.mean[0] + params.rotation[1] * g.mean[1] + params.rotation[2] * g.mean[2] + params.translation[0];
  const float y = params.rotation[3] * g.mean[0] + params.rotation[4] * g.mean[1] + params.rotation[5] * g.mean[2] + params.translation[1];
  const float z = params.rotation[6] * g.mean[0] + params.rotation[7] * g.mean[1] + params.rotation[8] * g.mean[2] + params.translation[2];
  if (!(z >= NEAR_PLANE)) return;
  const float fx = params.fx, fy = params.fy;
  const float tx = clamp(x / z, -params.lim_x, params.lim_x);
  const float ty = clamp(y / z, -params.lim_y, params.lim_y);
  const float j00 = fx / z, j02 = -fx * tx / z, j11 = fy / z, j12 = -fy * ty / z;
  float tm[6];
  for (int c = 0; c < 3; ++c) {
    tm[c] = j00 * params.rotation[c] + j02 * params.rotation[6 + c];
    tm[3 + c] = j11 * params.rotation[3 + c] + j12 * params.rotation[6 + c];
  }
  const float sigma[9] = float[9](g.cov[0], g.cov[1], g.cov[2], g.cov[1], g.cov[3], g.cov[4], g.cov[2], g.cov[4], g.cov[5]);
  float ts[6];
  for (int row = 0; row < 2; ++row) {
    for (int c = 0; c < 3; ++c) {
      ts[3 * row + c] = tm[3 * row] * sigma[c] + tm[3 * row + 1] * sigma[3 + c] + tm[3 * row + 2] * sigma[6 + c];
    }
  }
  const float a = ts[0] * tm[0] + ts[1] * tm[1] + ts[2] * tm[2] + COVARIANCE_BLUR;
  const float b = ts[0] * tm[3] + ts[1] * tm[4] + ts[2] * tm[5];
  const float c = ts[3] * tm[3] + ts[4] * tm[4] + ts[5] * tm[5] + COVARIANCE_BLUR;
  const float det = a * c - b * b;
  if (!(det > 0.0)) return;
  const float mid = 0.5 * (a + c);
  const float lambda_max = mid + sqrt(max(mid * mid - det, 0.0));
  const float radius = ceil(3.0 * sqrt(lambda_max));
  const float mx = fx * x / z + params.cx;
  const float my = fy * y / z + params.cy;
  const float fu0 = ceil(mx - radius - 0.5), fu1 = floor(mx + radius - 0.5);
  const float fv0 = ceil(my - radius - 0.5), fv1 = floor(my + radius - 0.5);
  const float w1 = float(params.width - 1u), h1 = float(params.height - 1u);
  if (!(fu1 >= 0.0 && fv1 >= 0.0 && fu0 <= w1 && fv0 <= h1)) return;
  s.mean_x = mx;
  s.mean_y = my;
  s.conic[0] = c / det;
  s.conic[1] = -b / det;
  s.conic[2] = a / det;
  s.depth = z;
  s.opacity = opacity;
  s.color = g.color;
  s.u0 = int(max(fu0, 0.0));
  s.u1 = int(min(fu1, w1));
  s.v0 = int(max(fv0, 0.0));
  s.v1 = int(min(fv1, h1));
  s.tiles = uint(s.u1 / int(TILE) - s.u0 / int(TILE) + 1) * uint(s.v1 / int(TILE) - s.v0 / int(TILE) + 1);
  splats[i] = s;
  // The keys this splat emits: one per tile touched, or one (quads).
  offsets[i] = params.quads != 0u ? 1u : s.tiles;
  if (params.quads != 0u) {
    atomicMin(s_depth_min, floatBitsToUint(z));
    atomicMax(s_depth_max, floatBitsToUint(z));
  }
}
