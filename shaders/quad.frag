#version 450
#extension GL_GOOGLE_include_directive : require
// The sorted-quad path, fragment stage: pixels outside the radius square are discarded (the quad
// may be the ellipse's oriented box), then DESIGN §5's α at the pixel centre (gl_FragCoord is the
// centre, u + 0.5), the 1/255 skip as a discard, premultiplied colour out; the fixed-function
// blender composites back to front ("over": src + (1 − src.α) × dst), see docs/decisions.md.
#include "contract.glsl"

layout(location = 0) flat in vec2 v_mean;
layout(location = 1) flat in vec3 v_conic;
layout(location = 2) flat in vec4 v_color;
layout(location = 3) flat in ivec4 v_bounds;
layout(location = 0) out vec4 out_color;

void main() {
  const ivec2 pixel = ivec2(gl_FragCoord.xy);
  if (pixel.x < v_bounds.x || pixel.x > v_bounds.y || pixel.y < v_bounds.z || pixel.y > v_bounds.w) discard;
  const float dx = gl_FragCoord.x - v_mean.x, dy = gl_FragCoord.y - v_mean.y;
  const float power = -0.5 * (v_conic.x * dx * dx + v_conic.z * dy * dy) - v_conic.y * dx * dy;
  const float alpha = min(MAX_ALPHA, v_color.w * exp(power));
  if (alpha < MIN_ALPHA) discard;
  out_color = vec4(v_color.rgb * alpha, alpha);
}
