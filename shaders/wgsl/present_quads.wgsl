// The sorted-quad path's last step, on the canvas: the blended RGBA16F target (premultiplied
// colour C, coverage A = 1 − T) over the background, C + (1 − A)·background — quad_resolve.comp's
// arithmetic, written by a full-screen triangle.
@group(0) @binding(0) var<storage, read> params: RasterParams;
@group(0) @binding(1) var target_: texture_2d<f32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
  let p = vec2f(f32((i << 1u) & 2u), f32(i & 2u));
  return vec4f(p * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs(@builtin(position) pos: vec4f) -> @location(0) vec4f {
  let c = textureLoad(target_, vec2i(pos.xy), 0);
  let bg = vec3f(params.background[0], params.background[1], params.background[2]);
  return vec4f(clamp(c.rgb + (1.0 - c.a) * bg, vec3f(0.0), vec3f(1.0)), 1.0);
}
