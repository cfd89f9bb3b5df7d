#version 450
#extension GL_GOOGLE_include_directive : require
// The sorted-quad path, last step: the blended target (premultiplied colour C and coverage
// A = 1 − T, RGBA16F) over the background, C + (1 − A)·background, to the RGBA8 image.
#include "raster_common.glsl"

WORKGROUP_QUAD_RESOLVE

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= params.width * params.height) return;
  const vec2 rg = unpackHalf2x16(hdr[2u * i]), ba = unpackHalf2x16(hdr[2u * i + 1u]);
  const vec3 c = vec3(rg, ba.x) + (1.0 - ba.y) * vec3(params.background[0], params.background[1], params.background[2]);
  const uvec3 q = uvec3(floor(255.0 * clamp(c, 0.0, 1.0) + 0.5));
  image[i] = q.x | (q.y << 8) | (q.z << 16) | (255u << 24);
}
