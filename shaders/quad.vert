#version 450
#extension GL_GOOGLE_include_directive : require
// The sorted-quad path (DESIGN §5b), vertex stage: splat i counted from the back (the sorted order —
// front to back, ties by index — read in reverse) is vertices 6i..6i+5, two triangles. Its pixels
// are those of the radius square where α can pass the 1/255 test; the quad drawn is the smaller of
// the radius square and the oriented box around the ellipse α = 1/255, and the fragment stage
// discards what lies outside the square, so the pixels blended are exactly §5's (decisions.md).
// One non-instanced draw: small instances cost a GPU far more than the same vertices in one list.
#include "contract.glsl"

layout(std430, binding = 0) readonly buffer Params { RasterParams params; };
layout(std430, binding = 2) readonly buffer Splats { ProjectedSplat splats[]; };
layout(std430, binding = 4) readonly buffer Count { Counters counters; };
layout(std430, binding = 7) readonly buffer Values { uint values[]; };

layout(location = 0) flat out vec2 v_mean;     // pixels
layout(location = 1) flat out vec3 v_conic;    // Σ'⁻¹ as (a, b, c)
layout(location = 2) flat out vec4 v_color;    // rgb, opacity
layout(location = 3) flat out ivec4 v_bounds;  // the radius square: u0, u1, v0, v1

void main() {
  const uint vertex = uint(gl_VertexIndex);
  const uint splat = vertex / 6u;
  const uint corner = (0xda4u >> (2u * (vertex % 6u))) & 3u;  // corners 0 1 2, 2 1 3 of the quad
  const ProjectedSplat s = splats[values[params.sorted_half + counters.draw[0] / 6u - 1u - splat]];
  const float sx = (corner & 1u) != 0u ? 1.0 : -1.0;
  const float sy = (corner & 2u) != 0u ? 1.0 : -1.0;
  // Pixel u covers [u, u + 1): edges at u0 and u1 + 1 cover exactly the radius square's pixels.
  vec2 p = vec2(float(sx > 0.0 ? s.u1 + 1 : s.u0), float(sy > 0.0 ? s.v1 + 1 : s.v0));
  // The ellipse α = 1/255: dᵀ Σ'⁻¹ d = 2 ln(255 o), along the eigenvectors of Σ' (from the conic).
  const float ca = s.conic[0], cb = s.conic[1], cc = s.conic[2];
  const float inv = 1.0 / (ca * cc - cb * cb);
  const float sxx = cc * inv, sxy = -cb * inv, syy = ca * inv;
  const float mid = 0.5 * (sxx + syy);
  const float disc = sqrt(max(mid * mid - (sxx * syy - sxy * sxy), 0.0));
  const float l1 = mid + disc, l2 = max(mid - disc, 0.0);
  vec2 v1 = sxx >= syy ? vec2(1.0, 0.0) : vec2(0.0, 1.0);
  if (abs(sxy) > 1e-6 * l1) v1 = normalize(vec2(sxy, l1 - sxx));
  const float k = 2.0 * log(255.0 * s.opacity);
  const float e1 = sqrt(k * l1) * 1.001 + 0.01, e2 = sqrt(k * l2) * 1.001 + 0.01;
  const float square = float(s.u1 - s.u0 + 1) * float(s.v1 - s.v0 + 1);
  if (4.0 * e1 * e2 < square) p = vec2(s.mean_x, s.mean_y) + sx * e1 * v1 + sy * e2 * vec2(-v1.y, v1.x);
  gl_Position = vec4(2.0 * p.x / float(params.width) - 1.0, 2.0 * p.y / float(params.height) - 1.0, 0.0, 1.0);
  v_mean = vec2(s.mean_x, s.mean_y);
  v_conic = vec3(ca, cb, cc);
  v_color = vec4(s.color[0], s.color[1], s.color[2], s.opacity);
  v_bounds = ivec4(s.u0, s.u1, s.v0, s.v1);
}
