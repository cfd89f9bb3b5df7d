#version 450
#extension GL_GOOGLE_include_directive : require
// Radix sort pass, step 1: each workgroup's 256-bin histogram of the current 8-bit digit, stored
// digit-major (hist[digit × groups + group]) so one exclusive scan gives every (digit, group) its
// output base, stable across groups.
#include "raster_common.glsl"

WORKGROUP_RADIX_HIST
shared uint counts[256];

void main() {
  const uint t = gl_LocalInvocationID.x, i = gl_GlobalInvocationID.x;
  counts[t] = 0u;
  barrier();
  if (i < pair_count()) {
    const uint key = pc.word == 0u ? keys_lo[pc.src + i] : keys_hi[pc.src + i];
    atomicAdd(counts[(key >> pc.shift) & 255u], 1u);
  }
  barrier();
  hist[t * counters.sort_groups + gl_WorkGroupID.x] = counts[t];
}
