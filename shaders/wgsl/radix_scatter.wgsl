// Radix sort pass, step 2: a stable scatter. An element's rank among equal digits is the number
// of earlier elements of its workgroup with the same digit, counted in the group's digits packed
// four to a word (a zero-byte count of word ^ digit·0x01010101): no subgroup operations (any or no
// subgroup size works), no atomics, two barriers. Output index = scanned base of (digit, group) + rank.

var<workgroup> s_digit: array<u32, 256>;
var<workgroup> s_packed: array<u32, 64>;

// Number of zero bytes in x (exact: no carries cross bytes).
fn zero_bytes(x: u32) -> u32 {
  let y = ((x & 0x7f7f7f7fu) + 0x7f7f7f7fu) | x;
  return countOneBits(~(y | 0x7f7f7f7fu));
}

@compute @workgroup_size(WG_RADIX_SCATTER_X)
fn main(@builtin(workgroup_id) wg: vec3u, @builtin(local_invocation_id) lid: vec3u, @builtin(global_invocation_id) gid: vec3u) {
  let t = lid.x;
  let i = gid.x;
  let valid = i < min(counters.num_pairs, params.pair_capacity);  // invalid lanes: the tail of the last group
  var lo = 0u;
  var hi = 0u;
  var value = 0u;
  if (valid) {
    lo = keys_lo[pc.src + i];
    hi = keys_hi[pc.src + i];
    value = values[pc.src + i];
  }
  let digit = (select(hi, lo, pc.word == 0u) >> pc.shift) & 255u;
  s_digit[t] = digit;
  workgroupBarrier();
  if (t < 64u) {
    s_packed[t] = s_digit[4u * t] | (s_digit[4u * t + 1u] << 8u) | (s_digit[4u * t + 2u] << 16u) | (s_digit[4u * t + 3u] << 24u);
  }
  workgroupBarrier();
  if (!valid) { return; }
  let pattern = digit * 0x01010101u;
  let full = t >> 2u;
  var rank = 0u;
  for (var w = 0u; w < full; w++) { rank += zero_bytes(s_packed[w] ^ pattern); }
  for (var r = 4u * full; r < t; r++) { rank += select(0u, 1u, s_digit[r] == digit); }
  let out_index = pc.dst + hist[digit * counters.sort_groups + wg.x] + rank;
  keys_lo[out_index] = lo;
  keys_hi[out_index] = hi;
  values[out_index] = value;
}
