// Shared by the raster passes (DESIGN §5): the per-pass "push constants" of the Vulkan pipeline
// (WebGPU has none) as a uniform in group 1 with a dynamic offset, one slot per radix pass.
struct Push {
  shift: u32,   // radix: bit offset of the digit
  word: u32,    // radix: 0 sorts keys_lo, 1 keys_hi
  src: u32,     // radix: base of the source half (0 or capacity)
  dst: u32,     // radix: base of the destination half
  target_: u32, // scans: 0 = offsets[num_gaussians], 1 = hist[256 × sort_groups]
}
@group(0) @binding(0) var<storage, read> params: RasterParams;
