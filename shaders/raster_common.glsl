// Bindings and push constants shared by the raster passes (DESIGN §5).
#include "gpu_layouts.glsl"

layout(std430, binding = 0) readonly buffer Params { RasterParams params; };
layout(std430, binding = 1) readonly buffer Cloud { DecodedGaussian gaussians[]; };
layout(std430, binding = 2) buffer Splats { ProjectedSplat splats[]; };
layout(std430, binding = 3) buffer Offsets { uint offsets[]; };     // tiles touched, scanned in place
layout(std430, binding = 4) buffer Count { Counters counters; };
layout(std430, binding = 5) buffer KeysLo { uint keys_lo[]; };      // depth bits, [2, capacity]
layout(std430, binding = 6) buffer KeysHi { uint keys_hi[]; };      // tile id, [2, capacity]
layout(std430, binding = 7) buffer Values { uint values[]; };       // Gaussian index, [2, capacity]
layout(std430, binding = 8) buffer Hist { uint hist[]; };           // [256, sort groups]
layout(std430, binding = 9) buffer Sums { uint sums[]; };           // scan block sums
layout(std430, binding = 10) buffer Ranges { uint ranges[]; };      // [tiles, 2] begin, end
layout(std430, binding = 11) buffer Image { uint image[]; };        // RGBA8 per pixel
layout(std430, binding = 12) buffer Hdr { uint hdr[]; };            // quads: the blended RGBA16F target, [pixels, 2]

layout(push_constant) uniform Push {
  uint shift;   // radix: bit offset of the digit
  uint word;    // radix: 0 sorts keys_lo, 1 keys_hi
  uint src;     // radix: base of the source half (0 or capacity)
  uint dst;     // radix: base of the destination half
  uint target;  // scans: 0 = offsets[num_gaussians], 1 = hist[256 × sort_groups]
} pc;

uint pair_count() { return min(counters.num_pairs, params.pair_capacity); }
uint scan_count() { return pc.target == 0u ? params.num_gaussians : 256u * counters.sort_groups; }
uint scan_read(uint i) { return pc.target == 0u ? offsets[i] : hist[i]; }
void scan_write(uint i, uint v) {
  if (pc.target == 0u) offsets[i] = v; else hist[i] = v;
}
