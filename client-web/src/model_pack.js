// The packed model file (docs/model-packing.md) in the browser: header and part table, inflate
// (the browser's own DecompressionStream, nothing fetched), the packed tensor table's rules, and
// the expansion into the §6 file that parseModel then checks and the renderer uploads — of the
// whole file, or of a prefix holding the head as a preview in the complete model's layout. The
// twin of core/src/model_pack.cpp, bit for bit: the same float32 roundings, so the expanded
// tensors equal what the C++ reader makes of the same bytes.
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

// Part 0, the head, then each level (dims N, Kr, Ks, Kc are the level's there), in file order:
// name, dtype, shape (dim names of contract.js DIMS, or numbers).
const HEAD = [
  ['level_count', U32, ['L', 'G']], ['position_box', F32, ['G', 6]], ['rotation_norm_range', F32, ['G', 2]],
  ['log_scale_range', F32, ['G', 6]], ['color_range', F32, ['G', 6]], ['opacity_range', F32, ['G', 2]], ['uses_expression', U8, ['G']],
  ['mlp_w0_q', U8, ['G', 'H', 73]], ['mlp_w0_scale', F32, ['G', 'H']], ['mlp_b0', F32, ['G', 'H']],
  ['mlp_w1_q', U8, ['G', 'B', 'H']], ['mlp_w1_scale', F32, ['G', 'B']], ['mlp_b1', F32, ['G', 'B']],
  ['bs_rotation_index', U32, ['Kr']], ['bs_scale_index', U32, ['Ks']], ['bs_color_index', U32, ['Kc']],
  ['node_component', U16, ['Ns']], ['bs_node_q', U8, ['Ns', 'B', 3]], ['bs_node_scale', F32, ['Ns']], ['joint_rest', F32, ['J', 3]],
];
const LEVEL = [
  ['position_q', U32, ['N']], ['rotation_q', U32, ['N']], ['rotation_norm_q', U8, ['N']], ['log_scale_q', U8, ['N', 3]],
  ['color_q', U8, ['N', 3]], ['opacity_q', U8, ['N']], ['skin_joint', U8, ['N', 4]], ['skin_weight_q', U8, ['N', 3]],
  ['node_index', U16, ['N', 3]], ['node_weight_q', U8, ['N', 2]],
  ['bs_rotation_q', U8, ['Kr', 'B', 4]], ['bs_rotation_scale', F32, ['Kr']], ['bs_scale_q', U8, ['Ks', 'B', 3]],
  ['bs_scale_scale', F32, ['Ks']], ['bs_color_q', U8, ['Kc', 'B', 3]], ['bs_color_scale', F32, ['Kc']],
];
const VERSION = 2;
export const MAX_LEVELS = 15;
// The header and part table of any packed file fit in this many bytes.
export const MAX_PRELUDE_BYTES = HEADER + 16 * (1 + MAX_LEVELS);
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

async function inflate(stored, length, part) {
  const out = new Uint8Array(length);
  let at = 0;
  const reader = new Blob([stored]).stream().pipeThrough(new DecompressionStream('deflate')).getReader();
  try {
    for (;;) {
      const { done, value } = await reader.read();
      if (done) break;
      if (at + value.length > length) fail(`part ${part}: its deflate stream inflates past its declared ${length} bytes`);
      out.set(value, at);
      at += value.length;
    }
  } catch (e) {
    if (e instanceof ModelError) throw e;
    fail(`part ${part}: its deflate stream is damaged (${e.message})`);
  } finally {
    reader.releaseLock();
  }
  if (at !== length) fail(`part ${part}: its deflate stream inflates to ${at} bytes (declared ${length})`);
  return out;
}

const u64 = (dv, at) => dv.getUint32(at, true) + 2 ** 32 * dv.getUint32(at + 4, true);

// What the first bytes of a packed file (a Uint8Array holding at least its header and part
// table) say of it: { manifestOffset, manifestLength, deflated, dataBytes, fileBytes, parts:
// [{ begin, end, stored, data }] } (parts[0] the head, then the levels). Throws a ModelError.
export function packedLayout(bytes, maxBytes = 256 * 1024 * 1024) {
  if (bytes.length < HEADER) fail(`header: truncated (${bytes.length} bytes, a packed model needs at least 32)`);
  if (!isPackedModel(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + 8))) fail("magic: not a packed Splatcast model (expected 'SPLATCAP')");
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.length);
  const version = dv.getUint32(8, true);
  if (version === 1) fail('version: packed version 1 is retired; pack the model again with `splatcast pack` (this reader knows 2)');
  if (version !== VERSION) fail(`version: packed version ${version} is not supported (this reader knows 2)`);
  const manifestLength = dv.getUint32(12, true);
  const dataBytes = u64(dv, 16);
  const flags = dv.getUint32(24, true), count = dv.getUint32(28, true);
  if (manifestLength > MAX_MANIFEST) fail(`manifest_length: ${manifestLength} bytes exceeds the limit`);
  if (flags > 1) fail(`flags: ${flags} (only bit 0, deflate, is defined)`);
  if (count < 2 || count > 1 + MAX_LEVELS) fail(`parts: ${count} (a head and 1 to ${MAX_LEVELS} levels)`);
  const prelude = HEADER + 16 * count;
  if (bytes.length < prelude) fail(`header: truncated (${bytes.length} bytes; the part table ends at ${prelude})`);
  if (dataBytes > maxBytes) fail(`data_length: ${dataBytes} bytes exceeds the limit of ${maxBytes} bytes`);
  const deflated = (flags & 1) === 1;
  const parts = [];
  let at = prelude + manifestLength, sum = 0;
  for (let p = 0; p < count; p++) {
    const stored = u64(dv, HEADER + 16 * p), data = u64(dv, HEADER + 16 * p + 8);
    if (stored > maxBytes || data > dataBytes - sum) fail(`parts[${p}]: ${stored} bytes stored, ${data} of data, past the file's ${dataBytes} bytes of data`);
    if (deflated ? data > 1032 * stored + 64 : stored !== data) fail(`parts[${p}]: ${data} bytes of data cannot come from ${stored} stored bytes`);
    sum += data;
    parts.push({ begin: at, end: at + stored, stored, data });
    at += stored;
  }
  if (sum !== dataBytes) fail(`data_length: ${dataBytes} bytes, but the parts hold ${sum}`);
  if (at > maxBytes) fail(`file: ${at} bytes exceeds the limit of ${maxBytes} bytes`);
  return { manifestOffset: prelude, manifestLength, deflated, dataBytes, fileBytes: at, parts };
}

// A whole packed model (an ArrayBuffer) -> the ArrayBuffer of its §6 file. Throws a ModelError
// naming the field on any breach. `maxBytes` caps the file and its inflated data (the loader's cap).
export async function expandPackedModel(buffer, maxBytes = 256 * 1024 * 1024) {
  const bytes = new Uint8Array(buffer);
  if (bytes.length > maxBytes) fail(`file: ${bytes.length} bytes exceeds the limit of ${maxBytes} bytes`);
  const layout = packedLayout(bytes, maxBytes);
  if (bytes.length !== layout.fileBytes) fail(`file: ${bytes.length} bytes, but its parts end at byte ${layout.fileBytes}`);
  return (await expandPackedPrefix(bytes, maxBytes)).buffer;
}

// A prefix of a packed model (a Uint8Array that holds at least its head) -> { buffer (the §6
// file of the complete model's layout, the Gaussians of levels not yet arrived invisible),
// levels, levelsPresent, gaussiansPresent, complete }. Only a preview: the content id verifies
// the whole file. The twin of the C++ unpack_model_prefix.
export async function expandPackedPrefix(bytes, maxBytes = 256 * 1024 * 1024) {
  const layout = packedLayout(bytes, maxBytes);
  if (bytes.length > layout.fileBytes) fail(`file: ${bytes.length} bytes, past the end of its last part (byte ${layout.fileBytes})`);
  if (bytes.length < layout.parts[0].end) fail(`prefix: ${bytes.length} bytes; the manifest and the head end at byte ${layout.parts[0].end}`);
  let manifest;
  try {
    manifest = fromBinary(ModelManifestSchema, bytes.subarray(layout.manifestOffset, layout.manifestOffset + layout.manifestLength));
  } catch (e) {
    fail(`manifest: ${layout.manifestLength} bytes are not a valid ModelManifest protobuf message (${e.message})`);
  }
  const levels = layout.parts.length - 1;
  const mc = manifest.counts;
  if (!mc) fail('counts: missing');
  const c = Object.fromEntries(Object.entries(DIMS).map(([dim, field]) => [dim, mc[field]]));
  c.L = levels;
  const { N, G, B, H } = c;
  if (G > 65536) fail(`counts: ${G} components (component indices are u16)`);
  if (manifest.tensors.length !== HEAD.length + levels * LEVEL.length) {
    fail(`tensors: ${manifest.tensors.length} in the table (a packed model of ${levels} levels has ${HEAD.length + levels * LEVEL.length})`);
  }
  // Checks the table entries of one part; views them once its data is there.
  const entries = (specs, first, counts, partBytes, part) => specs.map(([name, dtype, dims], i) => {
    const info = manifest.tensors[first + i];
    if (info.name !== name) fail(`tensors[${first + i}]: '${info.name.slice(0, 64)}' where '${name}' belongs (part ${part})`);
    const want = name === 'node_index' && c.Ns > 65536 ? U32 : dtype;
    if (info.dtype !== want) fail(`tensor '${name}' (part ${part}): dtype ${DType[info.dtype] ?? info.dtype} (need ${DType[want]})`);
    const shape = dims.map((d) => (typeof d === 'number' ? d : counts[d]));
    if (info.shape.length !== shape.length || info.shape.some((d, k) => Number(d) !== shape[k])) {
      fail(`tensor '${name}' (part ${part}): shape [${info.shape}] (the counts say [${shape}])`);
    }
    const length = shape.reduce((a, b) => a * b, 1) * BYTES[want];
    const offset = Number(info.offset);
    if (Number(info.byteLength) !== length) fail(`tensor '${name}' (part ${part}): ${info.byteLength} bytes (its shape needs ${length})`);
    if (offset % 4 !== 0 || offset + length > partBytes) fail(`tensor '${name}': offset ${offset} and ${length} bytes do not lie 4-aligned in part ${part} (${partBytes} bytes)`);
    return { name, type: TYPES[want], offset, count: length / BYTES[want] };
  });
  const view = (list, data) => Object.fromEntries(list.map((e) => [e.name, new e.type(data.buffer, data.byteOffset + e.offset, e.count)]));
  const readPart = async (p) => {
    const { begin, end, data } = layout.parts[p];
    const stored = bytes.subarray(begin, end);
    return layout.deflated ? inflate(stored, data, p) : stored.slice();
  };
  const finite = (t, name, nonNegative) => {
    t[name].forEach((v, i) => { if (!Number.isFinite(v) || (nonNegative && v < 0)) fail(`tensor '${name}'[${i}]: ${v} is not a ${nonNegative ? 'non-negative ' : ''}finite number`); });
  };
  const headList = entries(HEAD, 0, c, layout.parts[0].data, 0);
  const h = view(headList, await readPart(0));

  // Where each level's Gaussians go: slots by component, then level.
  const levelN = new Array(levels).fill(0), componentN = new Array(G).fill(0);
  for (let l = 0; l < levels; l++) {
    for (let g = 0; g < G; g++) {
      const k = h.level_count[l * G + g];
      if (k > N || levelN[l] + k > N || componentN[g] + k > N) fail(`tensor 'level_count': levels hold more than the ${N} Gaussians`);
      levelN[l] += k;
      componentN[g] += k;
    }
  }
  const total = componentN.reduce((a, b) => a + b, 0);
  if (total !== N) fail(`tensor 'level_count': levels hold ${total} of the ${N} Gaussians`);
  // firstSlot[l, g]: where level l's Gaussians of component g begin.
  const component = new Uint16Array(N), slotLevel = new Uint8Array(N), firstSlot = new Array(levels * G);
  {
    const next = new Array(G).fill(0);
    for (let g = 1; g < G; g++) next[g] = next[g - 1] + componentN[g - 1];
    for (let g = 0; g < G; g++) component.fill(g, next[g], next[g] + componentN[g]);
    for (let l = 0; l < levels; l++) {
      for (let g = 0; g < G; g++) {
        firstSlot[l * G + g] = next[g];
        slotLevel.fill(l, next[g], next[g] + h.level_count[l * G + g]);
        next[g] += h.level_count[l * G + g];
      }
    }
  }
  const keptNames = ['bs_rotation_index', 'bs_scale_index', 'bs_color_index'];
  const levelKept = Array.from({ length: levels }, () => [0, 0, 0]);
  keptNames.forEach((name, a) => {
    const kept = h[name];
    for (let i = 0; i < kept.length; i++) {
      if (kept[i] >= N) fail(`tensor '${name}': element ${i} is ${kept[i]}, not a Gaussian index (< ${N})`);
      if (i > 0 && kept[i] <= kept[i - 1]) fail(`tensor '${name}': not strictly ascending at element ${i}`);
      levelKept[slotLevel[kept[i]]][a]++;
    }
  });
  const levelLists = [];
  for (let l = 0; l < levels; l++) {
    const counts = { ...c, N: levelN[l], Kr: levelKept[l][0], Ks: levelKept[l][1], Kc: levelKept[l][2] };
    levelLists.push(entries(LEVEL, HEAD.length + l * LEVEL.length, counts, layout.parts[1 + l].data, 1 + l));
  }

  finite(h, 'position_box', false);
  for (const name of ['rotation_norm_range', 'log_scale_range', 'color_range', 'opacity_range']) finite(h, name, false);
  const rows = (t, qName, scaleName, width) => {
    finite(t, scaleName, true);
    if (width === 0) fail(`tensor '${qName}': rows of no values`);
    const q = t[qName], sc = t[scaleName];
    const out = new Float32Array(q.length);
    for (let i = 0; i < q.length; i++) out[i] = f((q[i] - 128) * sc[Math.floor(i / width)]);
    return out;
  };
  const box = h.position_box, normRange = h.rotation_norm_range, scaleRange = h.log_scale_range, colorRange = h.color_range,
    opacityRange = h.opacity_range;
  // Every slot starts as a placeholder: a Gaussian of opacity 0 at its component's box corner,
  // which no pixel ever sees (α = 0 is skipped), until its level arrives.
  const position = new Float32Array(3 * N), rotation = new Float32Array(4 * N), logScale = new Float32Array(3 * N),
    color = new Float32Array(3 * N), opacity = new Float32Array(N), skinJoint = new Uint8Array(4 * N),
    skinWeight = new Float32Array(4 * N), nodeWeight = new Float32Array(3 * N);
  const nodeIndex = c.Ns > 65536 ? new Uint32Array(3 * N) : new Uint16Array(3 * N);
  for (let s = 0; s < N; s++) {
    const g = component[s];
    for (let a = 0; a < 3; a++) {
      position[3 * s + a] = box[6 * g + a];
      logScale[3 * s + a] = scaleRange[(g * 3 + a) * 2];
      color[3 * s + a] = colorRange[(g * 3 + a) * 2];
    }
    rotation[4 * s] = 1;
    skinWeight[4 * s] = 1;
    nodeWeight[3 * s] = 1;
  }
  const bs = [new Float32Array(h.bs_rotation_index.length * B * 4), new Float32Array(h.bs_scale_index.length * B * 3),
    new Float32Array(h.bs_color_index.length * B * 3)];

  let levelsPresent = 0, gaussiansPresent = 0;
  for (let l = 0; l < levels; l++) {
    if (layout.parts[1 + l].end > bytes.length) break;   // this level, and every later one, has not arrived
    const t = view(levelLists[l], await readPart(1 + l));
    for (const name of ['bs_rotation_scale', 'bs_scale_scale', 'bs_color_scale']) finite(t, name, true);
    let j = 0;
    for (let g = 0; g < G; g++) {
      for (let m = 0; m < h.level_count[l * G + g]; m++, j++) {
        const s = firstSlot[l * G + g] + m;
        for (let a = 0; a < 3; a++) {
          const q = (t.position_q[j] >>> POSITION_SHIFT[a]) & POSITION_LEVELS[a];
          position[3 * s + a] = affine(q, box[6 * g + a], box[6 * g + 3 + a], POSITION_LEVELS[a]);
        }
        const norm = affine(t.rotation_norm_q[j], normRange[2 * g], normRange[2 * g + 1], 255);
        const bits = t.rotation_q[j];
        const largest = (bits >>> 29) & 3, negative = bits >>> 31;
        const small = [0, 1, 2].map((i) => affine((bits >>> ROTATION_SHIFT[i]) & ROTATION_LEVELS[i], -ROTATION_SPAN, ROTATION_SPAN, ROTATION_LEVELS[i]));
        let sum = 0;
        for (const v of small) sum += v * v;
        const big = f(Math.sqrt(Math.max(0, 1 - sum)));
        let slot = 0;
        for (let i = 0; i < 4; i++) {
          const u = i === largest ? big : small[slot++];
          rotation[4 * s + i] = f((negative ? -u : u) * norm);
        }
        for (let a = 0; a < 3; a++) {
          const r = (g * 3 + a) * 2;
          logScale[3 * s + a] = affine(t.log_scale_q[3 * j + a], scaleRange[r], scaleRange[r + 1], 255);
          color[3 * s + a] = affine(t.color_q[3 * j + a], colorRange[r], colorRange[r + 1], 255);
        }
        opacity[s] = affine(t.opacity_q[j], opacityRange[2 * g], opacityRange[2 * g + 1], 255);
        let rest = 0;
        for (let m2 = 0; m2 < 4; m2++) skinJoint[4 * s + m2] = t.skin_joint[4 * j + m2];
        for (let m2 = 0; m2 < 3; m2++) {
          const w = affine(t.skin_weight_q[3 * j + m2], 0, 1, 255);
          skinWeight[4 * s + 1 + m2] = w;
          rest = f(rest + w);
        }
        skinWeight[4 * s] = Math.max(0, f(1 - rest));
        const wa = affine(t.node_weight_q[2 * j], 0, 1, 255), wb = affine(t.node_weight_q[2 * j + 1], 0, 1, 255);
        nodeWeight[3 * s] = wa;
        nodeWeight[3 * s + 1] = wb;
        nodeWeight[3 * s + 2] = Math.max(0, f(1 - f(wa + wb)));
        for (let m2 = 0; m2 < 3; m2++) nodeIndex[3 * s + m2] = t.node_index[3 * j + m2];
      }
    }
    // Its blendshape rows, into the kept lists' rows of its slots.
    [['bs_rotation_q', 'bs_rotation_scale', 4], ['bs_scale_q', 'bs_scale_scale', 3], ['bs_color_q', 'bs_color_scale', 3]].forEach(([qName, scaleName, w], a) => {
      const width = B * w;
      const values = rows(t, qName, scaleName, width);
      const kept = h[keptNames[a]];
      let row = 0;
      for (let i = 0; i < kept.length; i++) {
        if (slotLevel[kept[i]] !== l) continue;
        bs[a].set(values.subarray(row * width, (row + 1) * width), i * width);
        row++;
      }
    });
    levelsPresent++;
    gaussiansPresent += levelN[l];
  }

  const floats = {
    position, rotation, log_scale: logScale, color, opacity, skin_weight: skinWeight, node_weight: nodeWeight,
    mlp_w0: rows(h, 'mlp_w0_q', 'mlp_w0_scale', 73), mlp_b0: h.mlp_b0, mlp_w1: rows(h, 'mlp_w1_q', 'mlp_w1_scale', H), mlp_b1: h.mlp_b1,
    bs_rotation: bs[0], bs_scale: bs[1], bs_color: bs[2], bs_node: rows(h, 'bs_node_q', 'bs_node_scale', B * 3),
  };
  const plain = {
    component, skin_joint: skinJoint, node_index: nodeIndex, uses_expression: h.uses_expression,
    bs_rotation_index: h.bs_rotation_index, bs_scale_index: h.bs_scale_index, bs_color_index: h.bs_color_index,
    node_component: h.node_component, joint_rest: h.joint_rest,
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
  return { buffer: file.buffer, levels, levelsPresent, gaussiansPresent, complete: levelsPresent === levels };
}
