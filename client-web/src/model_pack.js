// The packed model file (docs/model-packing.md) in the browser: header, inflate (the browser's own
// DecompressionStream, nothing fetched), the packed tensor table's rules, and the expansion into
// the §6 file that parseModel then checks and the renderer uploads. The twin of
// core/src/model_pack.cpp, bit for bit: the same float32 roundings, so the expanded tensors equal
// what the C++ reader makes of the same file.
import { clone, create, fromBinary, toBinary } from '@bufbuild/protobuf';
import { DType, ModelManifestSchema, TensorInfoSchema } from '../gen/splatcast/model_pb.js';
import { DIMS, TENSORS } from '../gen/contract.js';
import { ModelError } from './model.js';
import { floatToHalf } from './pose.js';

const MAGIC = 'SPLATCAP';
const HEADER = 32;
const MAX_MANIFEST = 1 << 20;
const ALIGN = 256;
const BYTES = { [DType.DTYPE_F16]: 2, [DType.DTYPE_F32]: 4, [DType.DTYPE_U8]: 1, [DType.DTYPE_U16]: 2, [DType.DTYPE_U32]: 4, [DType.DTYPE_I32]: 4 };
const TYPES = { [DType.DTYPE_F32]: Float32Array, [DType.DTYPE_U8]: Uint8Array, [DType.DTYPE_U16]: Uint16Array, [DType.DTYPE_U32]: Uint32Array };
const { DTYPE_F32: F32, DTYPE_U8: U8, DTYPE_U16: U16, DTYPE_U32: U32 } = DType;

// In file order: name, dtype, shape (dim names of contract.js DIMS, or numbers).
const PACKED = [
  ['component_count', U32, ['G']], ['position_q', U32, ['N']], ['position_box', F32, ['G', 6]],
  ['rotation_q', U32, ['N']], ['rotation_norm_q', U8, ['N']], ['rotation_norm_range', F32, ['G', 2]],
  ['log_scale_q', U8, ['N', 3]], ['log_scale_range', F32, ['G', 6]], ['color_q', U8, ['N', 3]], ['color_range', F32, ['G', 6]],
  ['opacity_q', U8, ['N']], ['opacity_range', F32, ['G', 2]], ['skin_joint', U8, ['N', 4]], ['skin_weight_q', U8, ['N', 3]],
  ['node_index', U16, ['N', 3]], ['node_weight_q', U8, ['N', 2]], ['uses_expression', U8, ['G']],
  ['mlp_w0_q', U8, ['G', 'H', 73]], ['mlp_w0_scale', F32, ['G', 'H']], ['mlp_b0', F32, ['G', 'H']],
  ['mlp_w1_q', U8, ['G', 'B', 'H']], ['mlp_w1_scale', F32, ['G', 'B']], ['mlp_b1', F32, ['G', 'B']],
  ['bs_rotation_index', U32, ['Kr']], ['bs_rotation_q', U8, ['Kr', 'B', 4]], ['bs_rotation_scale', F32, ['Kr']],
  ['bs_scale_index', U32, ['Ks']], ['bs_scale_q', U8, ['Ks', 'B', 3]], ['bs_scale_scale', F32, ['Ks']],
  ['bs_color_index', U32, ['Kc']], ['bs_color_q', U8, ['Kc', 'B', 3]], ['bs_color_scale', F32, ['Kc']],
  ['node_component', U16, ['Ns']], ['bs_node_q', U8, ['Ns', 'B', 3]], ['bs_node_scale', F32, ['Ns']], ['joint_rest', F32, ['J', 3]],
];
const POSITION_LEVELS = [2047, 2047, 1023];
const POSITION_SHIFT = [0, 11, 22];
const ROTATION_SPAN = Math.fround(0.70710678);
const ROTATION_LEVELS = [1023, 1023, 511];
const ROTATION_SHIFT = [0, 10, 20];
const f = Math.fround;

function fail(msg) { throw new ModelError(msg); }

// The C++ affine_value: lo + (hi - lo)·q/levels in double, rounded to float.
const affine = (q, lo, hi, levels) => (hi > lo ? f(lo + (hi - lo) * q / levels) : lo);

export function isPackedModel(buffer) {
  const b = new Uint8Array(buffer, 0, Math.min(8, buffer.byteLength));
  return b.length === 8 && String.fromCharCode(...b) === MAGIC;
}

async function inflate(stored, length) {
  const out = new Uint8Array(length);
  let at = 0;
  const reader = new Blob([stored]).stream().pipeThrough(new DecompressionStream('deflate')).getReader();
  try {
    for (;;) {
      const { done, value } = await reader.read();
      if (done) break;
      if (at + value.length > length) fail(`data: the deflate stream inflates past its declared ${length} bytes`);
      out.set(value, at);
      at += value.length;
    }
  } catch (e) {
    if (e instanceof ModelError) throw e;
    fail(`data: the deflate stream is damaged (${e.message})`);
  } finally {
    reader.releaseLock();
  }
  if (at !== length) fail(`data: the deflate stream inflates to ${at} bytes (declared ${length})`);
  return out;
}

// A packed model (an ArrayBuffer) -> the ArrayBuffer of its §6 file. Throws a ModelError naming
// the field on any breach. `maxBytes` caps the inflated data (the loader's file cap).
export async function expandPackedModel(buffer, maxBytes = 256 * 1024 * 1024) {
  const bytes = new Uint8Array(buffer);
  if (bytes.length > maxBytes) fail(`file: ${bytes.length} bytes exceeds the limit of ${maxBytes} bytes`);
  if (bytes.length < HEADER) fail(`header: truncated (${bytes.length} bytes, a packed model needs at least 32)`);
  if (!isPackedModel(buffer)) fail("magic: not a packed Splatcast model (expected 'SPLATCAP')");
  const dv = new DataView(buffer);
  const version = dv.getUint32(8, true);
  if (version !== 1) fail(`version: packed version ${version} is not supported (this reader knows 1)`);
  const ml = dv.getUint32(12, true);
  const dataLength = dv.getUint32(16, true) + 2 ** 32 * dv.getUint32(20, true);
  const flags = dv.getUint32(24, true);
  if (ml > MAX_MANIFEST) fail(`manifest_length: ${ml} bytes exceeds the limit`);
  if (HEADER + ml > bytes.length) fail(`manifest_length: ${ml} bytes run past the end`);
  if (flags > 1 || dv.getUint32(28, true) !== 0) fail(`flags: ${flags} (only bit 0, deflate, is defined; the reserved word must be 0)`);
  if (dataLength > maxBytes) fail(`data_length: ${dataLength} bytes exceeds the limit of ${maxBytes} bytes`);
  let manifest;
  try {
    manifest = fromBinary(ModelManifestSchema, bytes.subarray(HEADER, HEADER + ml));
  } catch (e) {
    fail(`manifest: ${ml} bytes are not a valid ModelManifest protobuf message (${e.message})`);
  }
  const stored = bytes.subarray(HEADER + ml);
  let region;
  if (flags & 1) {
    // Deflate expands at most 1032:1: a larger claim is refused before anything is allocated.
    if (dataLength > 1032 * stored.length + 64) fail(`data_length: ${dataLength} bytes cannot come from a ${stored.length}-byte deflate stream`);
    region = await inflate(stored, dataLength);
  } else {
    if (stored.length !== dataLength) fail(`data: ${stored.length} bytes after the manifest (need ${dataLength})`);
    region = stored.slice();
  }
  const mc = manifest.counts;
  if (!mc) fail('counts: missing');
  const c = Object.fromEntries(Object.entries(DIMS).map(([dim, field]) => [dim, mc[field]]));
  if (manifest.tensors.length !== PACKED.length) fail(`tensors: ${manifest.tensors.length} in the table (a packed model has ${PACKED.length})`);
  const t = {};
  PACKED.forEach(([name, dtype, dims], i) => {
    const info = manifest.tensors[i];
    if (info.name !== name) fail(`tensors[${i}]: '${info.name.slice(0, 64)}' where '${name}' belongs`);
    const want = name === 'node_index' && c.Ns > 65536 ? U32 : dtype;
    if (info.dtype !== want) fail(`tensor '${name}': dtype ${DType[info.dtype] ?? info.dtype} (need ${DType[want]})`);
    const shape = dims.map((d) => (typeof d === 'number' ? d : c[d]));
    if (info.shape.length !== shape.length || info.shape.some((d, k) => Number(d) !== shape[k])) {
      fail(`tensor '${name}': shape [${info.shape}] (the counts say [${shape}])`);
    }
    const length = shape.reduce((a, b) => a * b, 1) * BYTES[want];
    const offset = Number(info.offset);
    if (Number(info.byteLength) !== length) fail(`tensor '${name}': ${info.byteLength} bytes (its shape needs ${length})`);
    if (offset % 4 !== 0 || offset + length > dataLength) fail(`tensor '${name}': offset ${offset} and ${length} bytes do not lie 4-aligned in the ${dataLength}-byte data region`);
    t[name] = new TYPES[want](region.buffer, region.byteOffset + offset, length / BYTES[want]);
  });
  const finite = (name, nonNegative) => {
    t[name].forEach((v, i) => { if (!Number.isFinite(v) || (nonNegative && v < 0)) fail(`tensor '${name}'[${i}]: ${v} is not a ${nonNegative ? 'non-negative ' : ''}finite number`); });
  };
  const { N, G, B, H } = c;
  const component = new Uint16Array(N);
  let total = 0;
  for (let g = 0; g < G; g++) {
    const n = t.component_count[g];
    if (total + n > N) fail(`tensor 'component_count': components hold more than the ${N} Gaussians`);
    component.fill(g, total, total + n);
    total += n;
  }
  if (total !== N) fail(`tensor 'component_count': components hold ${total} of the ${N} Gaussians`);

  finite('position_box', false);
  const position = new Float32Array(3 * N);
  for (let k = 0; k < N; k++) {
    const b = 6 * component[k];
    for (let a = 0; a < 3; a++) {
      const q = (t.position_q[k] >>> POSITION_SHIFT[a]) & POSITION_LEVELS[a];
      position[3 * k + a] = affine(q, t.position_box[b + a], t.position_box[b + 3 + a], POSITION_LEVELS[a]);
    }
  }
  const ranged = (qName, rangeName, channels) => {
    finite(rangeName, false);
    const q = t[qName], range = t[rangeName];
    const out = new Float32Array(q.length);
    for (let k = 0; k < N; k++) {
      for (let ch = 0; ch < channels; ch++) {
        const r = (component[k] * channels + ch) * 2;
        out[k * channels + ch] = affine(q[k * channels + ch], range[r], range[r + 1], 255);
      }
    }
    return out;
  };
  const norms = ranged('rotation_norm_q', 'rotation_norm_range', 1);
  const rotation = new Float32Array(4 * N);
  for (let k = 0; k < N; k++) {
    const bits = t.rotation_q[k];
    const largest = (bits >>> 29) & 3, negative = bits >>> 31;
    const small = [0, 1, 2].map((s) => affine((bits >>> ROTATION_SHIFT[s]) & ROTATION_LEVELS[s], -ROTATION_SPAN, ROTATION_SPAN, ROTATION_LEVELS[s]));
    let sum = 0;
    for (const v of small) sum += v * v;
    const big = f(Math.sqrt(Math.max(0, 1 - sum)));
    let slot = 0;
    for (let i = 0; i < 4; i++) {
      const u = i === largest ? big : small[slot++];
      rotation[4 * k + i] = f((negative ? -u : u) * norms[k]);
    }
  }
  const logScale = ranged('log_scale_q', 'log_scale_range', 3);
  const color = ranged('color_q', 'color_range', 3);
  const opacity = ranged('opacity_q', 'opacity_range', 1);
  const skinWeight = new Float32Array(4 * N), nodeWeight = new Float32Array(3 * N);
  for (let k = 0; k < N; k++) {
    let rest = 0;
    for (let m = 0; m < 3; m++) {
      const w = affine(t.skin_weight_q[3 * k + m], 0, 1, 255);
      skinWeight[4 * k + 1 + m] = w;
      rest = f(rest + w);
    }
    skinWeight[4 * k] = Math.max(0, f(1 - rest));
    const a = affine(t.node_weight_q[2 * k], 0, 1, 255), b = affine(t.node_weight_q[2 * k + 1], 0, 1, 255);
    nodeWeight[3 * k] = a;
    nodeWeight[3 * k + 1] = b;
    nodeWeight[3 * k + 2] = Math.max(0, f(1 - f(a + b)));
  }
  const rows = (qName, scaleName, width) => {
    finite(scaleName, true);
    if (width === 0) fail(`tensor '${qName}': rows of no values`);
    const q = t[qName], s = t[scaleName];
    const out = new Float32Array(q.length);
    for (let i = 0; i < q.length; i++) out[i] = f((q[i] - 128) * s[Math.floor(i / width)]);
    return out;
  };
  const floats = {
    position, rotation, log_scale: logScale, color, opacity, skin_weight: skinWeight, node_weight: nodeWeight,
    mlp_w0: rows('mlp_w0_q', 'mlp_w0_scale', 73), mlp_b0: t.mlp_b0, mlp_w1: rows('mlp_w1_q', 'mlp_w1_scale', H), mlp_b1: t.mlp_b1,
    bs_rotation: rows('bs_rotation_q', 'bs_rotation_scale', B * 4), bs_scale: rows('bs_scale_q', 'bs_scale_scale', B * 3),
    bs_color: rows('bs_color_q', 'bs_color_scale', B * 3), bs_node: rows('bs_node_q', 'bs_node_scale', B * 3),
  };
  const plain = {
    component, skin_joint: t.skin_joint, node_index: t.node_index, uses_expression: t.uses_expression,
    bs_rotation_index: t.bs_rotation_index, bs_scale_index: t.bs_scale_index, bs_color_index: t.bs_color_index,
    node_component: t.node_component, joint_rest: t.joint_rest,
  };

  // The §6 file: the contract's tensors in order, 256-byte aligned after the manifest, whose
  // length depends on the offsets' varint sizes (iterated to a fixed point, as the C++ writer).
  const blobs = TENSORS.map((spec) => {
    const dtype = spec.name === 'node_index' ? (c.Ns > 65536 ? U32 : U16) : spec.dtypes[0];
    const shape = spec.shape.map((d) => (typeof d === 'number' ? d : c[d]));
    let data;
    if (dtype === DType.DTYPE_F16) {
      const src = floats[spec.name];
      data = new Uint16Array(src.length);
      for (let i = 0; i < src.length; i++) data[i] = floatToHalf(src[i]);
    } else {
      data = plain[spec.name];
    }
    return { spec, dtype, shape, data: new Uint8Array(data.buffer, data.byteOffset, data.byteLength) };
  });
  const out = clone(ModelManifestSchema, manifest);
  out.tensors = blobs.map((b) => create(TensorInfoSchema, { name: b.spec.name, dtype: b.dtype, shape: b.shape.map(BigInt), offset: 0n,
    byteLength: BigInt(b.data.length) }));
  let manifestBytes;
  let offsets = [];
  for (let round = 0; round < 8; round++) {
    manifestBytes = toBinary(ModelManifestSchema, out);
    let cursor = 16 + manifestBytes.length;
    let changed = false;
    offsets = blobs.map((b, i) => {
      const offset = Math.ceil(cursor / ALIGN) * ALIGN;
      if (out.tensors[i].offset !== BigInt(offset)) changed = true;
      out.tensors[i].offset = BigInt(offset);
      cursor = offset + b.data.length;
      return offset;
    });
    if (!changed) break;
  }
  const size = offsets[offsets.length - 1] + blobs[blobs.length - 1].data.length;
  const file = new Uint8Array(size);
  file.set([...'SPLATCAV'].map((ch) => ch.charCodeAt(0)), 0);
  const fv = new DataView(file.buffer);
  fv.setUint32(8, 1, true);
  fv.setUint32(12, manifestBytes.length, true);
  file.set(manifestBytes, 16);
  blobs.forEach((b, i) => file.set(b.data, offsets[i]));
  return file.buffer;
}
