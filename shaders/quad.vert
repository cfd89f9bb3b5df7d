#version 450
#extension GL_GOOGLE_include_directive : require
// The sorted-quad path (DESIGN §5b), vertex stage: instance i is the i-th splat from the back
// (the sorted order — front to back, ties by index — read in reverse), drawn as its radius square (pixel bounds u0..u1 × v0..v1, clipped to the image) — a triangle
// strip of 4 vertices. The splat's parameters go to the fragment stage unchanged (flat).
#include "gpu_layouts.glsl"

layout(std430, binding = 0) readonly buffer Params { RasterParams params; };
layout(std430, binding = 2) readonly buffer Splats { ProjectedSplat splats[]; };
layout(std430, binding = 4) readonly buffer Count { Counters counters; };
layout(std430, binding = 7) readonly buffer Values { uint values[]; };

layout(location = 0) flat out vec2 v_mean;     // pixels
layout(location = 1) flat out vec3 v_conic;    // Σ'⁻¹ as (a, b, c)
layout(location = 2) flat out vec4 v_color;    // rgb, opacity

void main() {
  const uint back_to_front = counters.draw[1] - 1u - uint(gl_InstanceIndex);
  const ProjectedSplat s = splats[values[params.sorted_half + back_to_front]];
  const uint corner = uint(gl_VertexIndex);
  // Pixel u covers [u, u + 1): the square's edges are at u0 and u1 + 1, so exactly the pixels
  // whose centres lie in the radius square are rasterised.
  const float x = float((corner & 1u) != 0u ? s.u1 + 1 : s.u0);
  const float y = float((corner & 2u) != 0u ? s.v1 + 1 : s.v0);
  gl_Position = vec4(2.0 * x / float(params.width) - 1.0, 2.0 * y / float(params.height) - 1.0, 0.0, 1.0);
  v_mean = vec2(s.mean_x, s.mean_y);
  v_conic = vec3(s.conic[0], s.conic[1], s.conic[2]);
  v_color = vec4(s.color[0], s.color[1], s.color[2], s.opacity);
}
