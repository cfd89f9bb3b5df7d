// The sorted-quad path (DESIGN §5b), the twin of quad.vert and quad.frag: instance i is the i-th
// splat from the back (the sorted order read in reverse), drawn as its radius square (a 4-vertex
// strip); the fragment stage evaluates §5's α at the pixel centre, discards α < 1/255 and writes
// premultiplied colour, which the blender composites back to front ("over") into RGBA16F.
@group(0) @binding(0) var<storage, read> params: RasterParams;
@group(0) @binding(2) var<storage, read> splats: array<ProjectedSplat>;
@group(0) @binding(4) var<storage, read> counters: Counters;
@group(0) @binding(7) var<storage, read> values: array<u32>;

struct Varyings {
  @builtin(position) position: vec4f,
  @location(0) @interpolate(flat) mean: vec2f,
  @location(1) @interpolate(flat) conic: vec3f,
  @location(2) @interpolate(flat) color: vec4f,   // rgb, opacity
}

@vertex
fn vs(@builtin(vertex_index) corner: u32, @builtin(instance_index) instance: u32) -> Varyings {
  let s = splats[values[params.sorted_half + counters.draw[1] - 1u - instance]];
  // Pixel u covers [u, u + 1): edges at u0 and u1 + 1 cover exactly the radius square's pixels.
  let x = f32(select(s.u0, s.u1 + 1, (corner & 1u) != 0u));
  let y = f32(select(s.v0, s.v1 + 1, (corner & 2u) != 0u));
  var out: Varyings;
  // WebGPU's clip space has +y up; image rows go down.
  out.position = vec4f(2.0 * x / f32(params.width) - 1.0, 1.0 - 2.0 * y / f32(params.height), 0.0, 1.0);
  out.mean = vec2f(s.mean_x, s.mean_y);
  out.conic = vec3f(s.conic[0], s.conic[1], s.conic[2]);
  out.color = vec4f(s.color[0], s.color[1], s.color[2], s.opacity);
  return out;
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4f {
  // The fragment's position is its pixel centre (u + 0.5, v + 0.5) in framebuffer coordinates.
  let dx = in.position.x - in.mean.x;
  let dy = in.position.y - in.mean.y;
  let power = -0.5 * (in.conic.x * dx * dx + in.conic.z * dy * dy) - in.conic.y * dx * dy;
  let alpha = min(0.99, in.color.w * exp(power));
  if (alpha < 1.0 / 255.0) { discard; }
  return vec4f(in.color.rgb * alpha, alpha);
}
