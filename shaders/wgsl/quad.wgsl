// The sorted-quad path (DESIGN §5b), the twin of quad.vert and quad.frag: instance i is the i-th
// splat from the back (the sorted order read in reverse), vertices 6i..6i+5 its two triangles. Its pixels are those of the radius square
// where α can pass the 1/255 test; the quad drawn is the smaller of the radius square and the
// oriented box around the ellipse α = 1/255 (plus a pixel), and the fragment stage discards what
// lies outside the square, so the pixels blended are exactly §5's (docs/decisions.md). The fragment
// stage evaluates §5's α at the pixel centre, discards α < 1/255 and writes premultiplied colour,
// which the blender composites back to front ("over") into RGBA16F.
@group(0) @binding(0) var<storage, read> params: RasterParams;
@group(0) @binding(2) var<storage, read> splats: array<ProjectedSplat>;
@group(0) @binding(4) var<storage, read> counters: Counters;
@group(0) @binding(7) var<storage, read> values: array<u32>;

struct Varyings {
  @builtin(position) position: vec4f,
  @location(0) @interpolate(flat) mean: vec2f,
  @location(1) @interpolate(flat) conic: vec3f,
  @location(2) @interpolate(flat) color: vec4f,   // rgb, opacity
  @location(3) @interpolate(flat) bounds: vec4i,  // the radius square: u0, u1, v0, v1
}

@vertex
fn vs(@builtin(vertex_index) vertex: u32) -> Varyings {
  // Six vertices (two triangles) per splat in one non-instanced draw: small instances cost a GPU
  // (and SwiftShader, 16 µs each) far more than the same vertices in one list.
  let splat = vertex / 6u;
  let corner = (0xda4u >> (2u * (vertex % 6u))) & 3u;   // corners 0 1 2, 2 1 3 of the quad
  let s = splats[values[params.sorted_half + counters.draw[0] / 6u - 1u - splat]];
  let sx = select(-1.0, 1.0, (corner & 1u) != 0u);
  let sy = select(-1.0, 1.0, (corner & 2u) != 0u);
  // Pixel u covers [u, u + 1): edges at u0 and u1 + 1 cover exactly the radius square's pixels.
  var p = vec2f(f32(select(s.u0, s.u1 + 1, sx > 0.0)), f32(select(s.v0, s.v1 + 1, sy > 0.0)));
  // The ellipse α = 1/255: dᵀ Σ'⁻¹ d = 2 ln(255 o), along the eigenvectors of Σ' (from the conic).
  let ca = s.conic[0];
  let cb = s.conic[1];
  let cc = s.conic[2];
  let inv = 1.0 / (ca * cc - cb * cb);
  let sxx = cc * inv;
  let sxy = -cb * inv;
  let syy = ca * inv;
  let mid = 0.5 * (sxx + syy);
  let disc = sqrt(max(mid * mid - (sxx * syy - sxy * sxy), 0.0));
  let l1 = mid + disc;
  let l2 = max(mid - disc, 0.0);
  var v1 = select(vec2f(0.0, 1.0), vec2f(1.0, 0.0), sxx >= syy);
  if (abs(sxy) > 1e-6 * l1) { v1 = normalize(vec2f(sxy, l1 - sxx)); }
  let k = 2.0 * log(255.0 * s.opacity);
  let e1 = sqrt(k * l1) * 1.001 + 0.01;
  let e2 = sqrt(k * l2) * 1.001 + 0.01;
  let square = f32(s.u1 - s.u0 + 1) * f32(s.v1 - s.v0 + 1);
  if (4.0 * e1 * e2 < square) {
    p = vec2f(s.mean_x, s.mean_y) + sx * e1 * v1 + sy * e2 * vec2f(-v1.y, v1.x);
  }
  var out: Varyings;
  // WebGPU's clip space has +y up; image rows go down.
  out.position = vec4f(2.0 * p.x / f32(params.width) - 1.0, 1.0 - 2.0 * p.y / f32(params.height), 0.0, 1.0);
  out.mean = vec2f(s.mean_x, s.mean_y);
  out.conic = vec3f(ca, cb, cc);
  out.color = vec4f(s.color[0], s.color[1], s.color[2], s.opacity);
  out.bounds = vec4i(s.u0, s.u1, s.v0, s.v1);
  return out;
}

@fragment
fn fs(in: Varyings) -> @location(0) vec4f {
  // The fragment's position is its pixel centre (u + 0.5, v + 0.5) in framebuffer coordinates.
  let u = i32(in.position.x);
  let v = i32(in.position.y);
  if (u < in.bounds.x || u > in.bounds.y || v < in.bounds.z || v > in.bounds.w) { discard; }
  let dx = in.position.x - in.mean.x;
  let dy = in.position.y - in.mean.y;
  let power = -0.5 * (in.conic.x * dx * dx + in.conic.z * dy * dy) - in.conic.y * dx * dy;
  let alpha = min(MAX_ALPHA, in.color.w * exp(power));
  if (alpha < MIN_ALPHA) { discard; }
  return vec4f(in.color.rgb * alpha, alpha);
}
