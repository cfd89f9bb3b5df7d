// The .sca model file (DESIGN.md §6) in the browser: header, manifest (protobuf, generated code),
// the tensor table and the loader rules that keep the GPU passes in bounds. Every refusal throws a
// ModelError naming the field, as the C++ reader does.
import { fromBinary } from '@bufbuild/protobuf';
import { DType, ModelManifestSchema } from '../gen/splatcast/model_pb.js';
import { DIMS, TENSORS } from '../gen/contract.js';

export class ModelError extends Error {}

const MAGIC = 'SPLATCAV';
const MAX_MANIFEST = 1 << 20;
const ALIGN = 256;
const LIMITS = { num_gaussians: [1, 1 << 24], num_components: [1, 65535], feature_size: [1, 64], hidden_size: [1, 256],
  num_nodes: [1, 1 << 24], num_joints: [55, 55] };
const BYTES = { [DType.DTYPE_F16]: 2, [DType.DTYPE_F32]: 4, [DType.DTYPE_U8]: 1, [DType.DTYPE_U16]: 2, [DType.DTYPE_U32]: 4, [DType.DTYPE_I32]: 4 };

// name -> [dtypes accepted, shape in counts]: the contract's tensor table (contract/contract.def).
const SPECS = Object.fromEntries(TENSORS.map((t) => [t.name, [t.dtypes, (c) => t.shape.map((d) => (typeof d === 'number' ? d : c[d]))]]));

function fail(msg) { throw new ModelError(msg); }

// Parses and checks a whole model file (an ArrayBuffer). Returns { manifest, counts, tensors, bytes }
// where tensors[name] = { dtype, shape, offset, byteLength, view } (view: a typed array over bytes).
export function parseModel(buffer) {
  const bytes = new Uint8Array(buffer);
  const size = bytes.length;
  if (size < 16) fail(`header: truncated (${size} bytes, a model file needs at least 16)`);
  if (String.fromCharCode(...bytes.subarray(0, 8)) !== MAGIC) fail("magic: not a Splatcast model (expected 'SPLATCAV')");
  const dv = new DataView(buffer);
  const version = dv.getUint32(8, true);
  if (version !== 1) fail(`version: ${version} is not supported (this reader knows version 1)`);
  const ml = dv.getUint32(12, true);
  if (ml > MAX_MANIFEST) fail(`manifest_length: ${ml} bytes exceeds the limit of ${MAX_MANIFEST} bytes`);
  if (16 + ml > size) fail(`manifest_length: ${ml} bytes at offset 16 run past the end of the file (${size} bytes)`);
  let manifest;
  try {
    manifest = fromBinary(ModelManifestSchema, bytes.subarray(16, 16 + ml));
  } catch (e) {
    fail(`manifest: ${ml} bytes are not a valid ModelManifest protobuf message (${e.message})`);
  }
  const mc = manifest.counts;
  if (!mc) fail('counts: missing');
  for (const [field, [lo, hi]] of Object.entries(LIMITS)) {
    const key = field.replace(/_([a-z])/g, (_, ch) => ch.toUpperCase());
    const v = mc[key];
    if (!(v >= lo && v <= hi)) fail(`counts.${field}: ${v} is outside [${lo}, ${hi}]`);
  }
  const c = Object.fromEntries(Object.entries(DIMS).map(([dim, field]) => [dim, mc[field]]));
  for (const k of ['Kr', 'Ks', 'Kc']) if (!(c[k] >= 0 && c[k] <= c.N)) fail(`counts: kept count ${c[k]} is above num_gaussians ${c.N}`);
  if (manifest.parents.length !== c.J) fail(`parents: ${manifest.parents.length} entries, counts.num_joints says ${c.J}`);
  manifest.parents.forEach((p, j) => {
    if (j === 0 ? p !== -1 : !(p >= 0 && p < j)) fail(`parents[${j}]: ${p} (must be ${j === 0 ? '-1' : `a joint index below ${j}`})`);
  });
  if (manifest.tensors.length > 64) fail(`tensors: ${manifest.tensors.length} entries (at most 64)`);

  const tensors = {};
  let cursor = 16 + ml;
  let previous = 'the manifest';
  for (const [i, info] of manifest.tensors.entries()) {
    const spec = SPECS[info.name];
    if (!spec) fail(`tensors[${i}]: unknown tensor name '${info.name.slice(0, 64)}'`);
    if (tensors[info.name]) fail(`tensor '${info.name}': listed twice`);
    if (!spec[0].includes(info.dtype)) fail(`tensor '${info.name}': dtype ${DType[info.dtype] ?? info.dtype} is not accepted`);
    const shape = info.shape.map(Number);
    const expected = spec[1](c);
    if (shape.length !== expected.length || shape.some((d, k) => d !== expected[k])) {
      fail(`tensor '${info.name}': shape [${shape}] (the counts require [${expected}])`);
    }
    const length = shape.reduce((a, b) => a * b, 1) * BYTES[info.dtype];
    const offset = Number(info.offset);
    if (Number(info.byteLength) !== length) fail(`tensor '${info.name}': byte_length ${info.byteLength} does not match shape [${shape}] (${length} bytes)`);
    if (offset % ALIGN !== 0) fail(`tensor '${info.name}': offset ${offset} is not ${ALIGN}-byte aligned`);
    if (offset < cursor) fail(`tensor '${info.name}': offset ${offset} overlaps ${previous}`);
    if (offset + length > size) fail(`tensor '${info.name}': bytes [${offset}, ${offset + length}) run past the end of the file (${size} bytes)`);
    const Type = { [DType.DTYPE_F16]: Uint16Array, [DType.DTYPE_F32]: Float32Array, [DType.DTYPE_U8]: Uint8Array, [DType.DTYPE_U16]: Uint16Array,
      [DType.DTYPE_U32]: Uint32Array, [DType.DTYPE_I32]: Int32Array }[info.dtype];
    tensors[info.name] = { dtype: info.dtype, shape, offset, byteLength: length, view: new Type(buffer, offset, length / BYTES[info.dtype]) };
    cursor = offset + length;
    previous = `'${info.name}'`;
  }
  for (const name of Object.keys(SPECS)) if (!tensors[name]) fail(`tensor '${name}': missing`);
  if (c.Ns > 65536 && tensors.node_index.dtype === DType.DTYPE_U16) fail(`tensor 'node_index': u16 cannot index ${c.Ns} nodes`);

  // Index ranges: everything a GPU pass uses as an index.
  const below = (name, limit, what) => {
    const v = tensors[name].view;
    for (let i = 0; i < v.length; i++) if (v[i] >= limit) fail(`tensor '${name}': element ${i} is ${v[i]}, not a ${what} (< ${limit})`);
  };
  below('component', c.G, 'component index');
  below('skin_joint', c.J, 'joint index');
  below('node_index', c.Ns, 'node index');
  below('node_component', c.G, 'component index');
  for (const name of ['bs_rotation_index', 'bs_scale_index', 'bs_color_index']) {
    const v = tensors[name].view;
    for (let i = 0; i < v.length; i++) {
      if (v[i] >= c.N) fail(`tensor '${name}': element ${i} is ${v[i]}, not a Gaussian index (< ${c.N})`);
      if (i > 0 && v[i] <= v[i - 1]) fail(`tensor '${name}': not strictly ascending at element ${i}`);
    }
  }
  for (const x of tensors.joint_rest.view) if (!Number.isFinite(x)) fail("tensor 'joint_rest': an element is not finite");
  return { manifest, counts: c, tensors, bytes, buffer };
}

// The model's default camera as the renderer's camera object, or null.
export function defaultCamera(model) {
  const d = model.manifest.defaultCamera;
  if (!d || d.worldToCamera.length !== 12) return null;
  return { width: d.width, height: d.height, fx: d.fx, fy: d.fy, cx: d.cx, cy: d.cy, worldToCamera: [...d.worldToCamera] };
}
