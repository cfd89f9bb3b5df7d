// Shows the raster image (RGBA8 words) on the canvas unchanged: a full-screen triangle whose
// fragments copy their pixel's bytes (a unorm target, so the bytes come out as they went in).
@group(0) @binding(0) var<storage, read> params: RasterParams;
@group(0) @binding(11) var<storage, read> image: array<u32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
  let p = vec2f(f32((i << 1u) & 2u), f32(i & 2u));
  return vec4f(p * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs(@builtin(position) pos: vec4f) -> @location(0) vec4f {
  let u = min(u32(pos.x), params.width - 1u);
  let v = min(u32(pos.y), params.height - 1u);
  return unpack4x8unorm(image[v * params.width + u]);
}
