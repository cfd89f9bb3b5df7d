#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 7: one workgroup per 16x16 tile, one invocation per pixel; the tile's splats are loaded
// 256 at a time into shared memory and blended front to back by the §5 rule. Up to 524,280 splats
// per tile on llvmpipe (its per-loop iteration cap: 2047 batches × 32 inner iterations); no limit
// on real GPUs.
#include "raster_common.glsl"

WORKGROUP_RASTER
shared vec4 s_geom[256];     // mean_x, mean_y, opacity, unused
shared vec4 s_conic[256];    // a, b, c, unused
shared vec4 s_color[256];
shared ivec4 s_bounds[256];  // u0, u1, v0, v1
shared uint s_done;

// The §5 rule for shared splat g at pixel (u, v); once `done`, later splats are skipped.
void blend(uint g, uint count, int u, int v, float px, float py, inout vec3 color, inout float transmittance, inout bool done) {
  if (done || g >= count) return;
  const ivec4 bd = s_bounds[g];
  if (u < bd.x || u > bd.y || v < bd.z || v > bd.w) return;
  const vec4 geom = s_geom[g];
  const vec4 conic = s_conic[g];
  const float dx = px - geom.x, dy = py - geom.y;
  const float power = -0.5 * (conic.x * dx * dx + conic.z * dy * dy) - conic.y * dx * dy;
  const float alpha = min(MAX_ALPHA, geom.z * exp(power));
  if (alpha < MIN_ALPHA) return;
  const float next = transmittance * (1.0 - alpha);
  if (next < MIN_TRANSMITTANCE) {
    done = true;
    return;
  }
  color += transmittance * alpha * s_color[g].xyz;
  transmittance = next;
}

void main() {
  const uint t = gl_LocalInvocationIndex;
  const uint tile = gl_WorkGroupID.y * params.tiles_x + gl_WorkGroupID.x;
  const int u = int(gl_GlobalInvocationID.x), v = int(gl_GlobalInvocationID.y);
  const bool inside = u < int(params.width) && v < int(params.height);
  const float px = float(u) + 0.5, py = float(v) + 0.5;
  const uint begin = ranges[2u * tile], end = ranges[2u * tile + 1u];
  vec3 color = vec3(0.0);
  float transmittance = 1.0;
  bool done = !inside;
  for (uint base = begin; base < end; base += 256u) {
    if (t == 0u) s_done = 0u;
    if (base + t < end) {
      const ProjectedSplat s = splats[values[base + t]];
      s_geom[t] = vec4(s.mean_x, s.mean_y, s.opacity, 0.0);
      s_conic[t] = vec4(s.conic[0], s.conic[1], s.conic[2], 0.0);
      s_color[t] = vec4(s.color[0], s.color[1], s.color[2], 0.0);
      s_bounds[t] = ivec4(s.u0, s.u1, s.v0, s.v1);
    }
    barrier();
    const uint count = min(256u, end - base);
    // Eight splats per iteration: llvmpipe caps a loop's iterations per invocation at 65535 (its
    // counter is not reset when the loop is re-entered), so the inner loop must stay short.
    for (uint g8 = 0u; g8 < count && !done; g8 += 8u) {
      blend(g8 + 0u, count, u, v, px, py, color, transmittance, done);
      blend(g8 + 1u, count, u, v, px, py, color, transmittance, done);
      blend(g8 + 2u, count, u, v, px, py, color, transmittance, done);
      blend(g8 + 3u, count, u, v, px, py, color, transmittance, done);
      blend(g8 + 4u, count, u, v, px, py, color, transmittance, done);
      blend(g8 + 5u, count, u, v, px, py, color, transmittance, done);
      blend(g8 + 6u, count, u, v, px, py, color, transmittance, done);
      blend(g8 + 7u, count, u, v, px, py, color, transmittance, done);
    }
    if (done) atomicAdd(s_done, 1u);
    barrier();
    if (s_done == 256u) break;
    barrier();
  }
  if (inside) {
    const vec3 c = color + transmittance * vec3(params.background[0], params.background[1], params.background[2]);
    const uvec3 q = uvec3(floor(255.0 * clamp(c, 0.0, 1.0) + 0.5));
    image[uint(v) * params.width + uint(u)] = q.x | (q.y << 8) | (q.z << 16) | (255u << 24);
  }
}
