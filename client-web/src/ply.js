// A static INRIA 3DGS PLY scene (binary little-endian) → DecodedGaussian records (16 floats each),
// by the §5 rule: o = sigmoid(opacity), s = exp(scale), q = normalize(rot), colour
// max(0.5 + 0.28209479 f_dc, 0) (SH degree 0; higher bands are read past and ignored).
export class PlyError extends Error {}

const SIZES = { char: 1, uchar: 1, int8: 1, uint8: 1, short: 2, ushort: 2, int16: 2, uint16: 2, int: 4, uint: 4, int32: 4, uint32: 4,
  float: 4, float32: 4, double: 8, float64: 8 };
const MAX_GAUSSIANS = 1 << 24;

export function parsePly(buffer, { dcIsRgb = false } = {}) {
  const bytes = new Uint8Array(buffer);
  const head = new TextDecoder('latin1').decode(bytes.subarray(0, Math.min(bytes.length, 1 << 16)));
  const end = head.indexOf('end_header\n');
  if (!head.startsWith('ply\n') || end < 0) throw new PlyError('ply: not a PLY file (no "ply" magic or no end_header in the first 64 KiB)');
  const lines = head.slice(0, end).split('\n');
  if (!lines.includes('format binary_little_endian 1.0')) throw new PlyError('ply: only binary_little_endian 1.0 PLY files are supported');
  const elements = [];
  for (const line of lines) {
    const t = line.trim().split(/\s+/);
    if (t[0] === 'element') elements.push({ name: t[1], count: Number(t[2]), props: [] });
    else if (t[0] === 'property') {
      if (!elements.length) throw new PlyError('ply: property before any element');
      if (t[1] === 'list') throw new PlyError(`ply: list property '${t[4]}' is not supported in a Gaussian scene`);
      if (!SIZES[t[1]]) throw new PlyError(`ply: unknown property type '${t[1]}'`);
      elements[elements.length - 1].props.push({ type: t[1], name: t[2] });
    }
  }
  if (elements.some((e) => e.name === 'chunk')) throw new PlyError('ply: this is a PlayCanvas compressed PLY (chunk element); convert it to the INRIA layout first');
  const vertex = elements[0];
  if (!vertex || vertex.name !== 'vertex') throw new PlyError("ply: the first element must be 'vertex'");
  const n = vertex.count;
  if (!(Number.isInteger(n) && n >= 1 && n <= MAX_GAUSSIANS)) throw new PlyError(`ply: vertex count ${vertex.count} outside 1..${MAX_GAUSSIANS}`);
  let stride = 0;
  const at = {};
  for (const p of vertex.props) {
    at[p.name] = { offset: stride, type: p.type };
    stride += SIZES[p.type];
  }
  const need = ['x', 'y', 'z', 'f_dc_0', 'f_dc_1', 'f_dc_2', 'opacity', 'scale_0', 'scale_1', 'scale_2', 'rot_0', 'rot_1', 'rot_2', 'rot_3'];
  for (const name of need) {
    if (!at[name]) throw new PlyError(`ply: vertex property '${name}' is missing (not an INRIA Gaussian scene)`);
    if (at[name].type !== 'float' && at[name].type !== 'float32') throw new PlyError(`ply: vertex property '${name}' must be float`);
  }
  const data = end + 'end_header\n'.length;
  if (data + n * stride > bytes.length) throw new PlyError(`ply: ${n} vertices of ${stride} bytes run past the end of the file (${bytes.length} bytes)`);
  const dv = new DataView(buffer, data, n * stride);
  const out = new Float32Array(16 * n);
  const sh0 = 0.28209479177387814;
  let bad = 0;
  const box = { min: [Infinity, Infinity, Infinity], max: [-Infinity, -Infinity, -Infinity] };
  for (let k = 0; k < n; k++) {
    const base = k * stride;
    const f = (name) => dv.getFloat32(base + at[name].offset, true);
    const x = f('x'), y = f('y'), z = f('z');
    let qw = f('rot_0'), qx = f('rot_1'), qy = f('rot_2'), qz = f('rot_3');
    const qn = Math.hypot(qw, qx, qy, qz);
    const vals = [x, y, z, qw, qx, qy, qz, f('scale_0'), f('scale_1'), f('scale_2'), f('opacity'), f('f_dc_0'), f('f_dc_1'), f('f_dc_2')];
    const o = 16 * k;
    if (!vals.every(Number.isFinite) || qn < 1e-12) {   // a broken record: left as a zero (culled) Gaussian
      bad++;
      continue;
    }
    qw /= qn; qx /= qn; qy /= qn; qz /= qn;
    const s = [Math.exp(vals[7]), Math.exp(vals[8]), Math.exp(vals[9])];
    const R = [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy),
      2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx),
      2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)];
    const cov = (i, j) => R[3 * i] * R[3 * j] * s[0] * s[0] + R[3 * i + 1] * R[3 * j + 1] * s[1] * s[1] + R[3 * i + 2] * R[3 * j + 2] * s[2] * s[2];
    out[o] = x; out[o + 1] = y; out[o + 2] = z;
    out[o + 3] = 1 / (1 + Math.exp(-vals[10]));
    out[o + 4] = cov(0, 0); out[o + 5] = cov(0, 1); out[o + 6] = cov(0, 2); out[o + 7] = cov(1, 1); out[o + 8] = cov(1, 2); out[o + 9] = cov(2, 2);
    for (let c = 0; c < 3; c++) out[o + 12 + c] = Math.max(dcIsRgb ? vals[11 + c] : 0.5 + sh0 * vals[11 + c], 0);
    const p = [x, y, z];
    for (let a = 0; a < 3; a++) { box.min[a] = Math.min(box.min[a], p[a]); box.max[a] = Math.max(box.max[a], p[a]); }
  }
  return { n, decoded: out, skipped: bad, box };
}

// A robust framing of the scene: the centre and radius holding most Gaussians (median and 90th percentile).
export function frameScene(decoded) {
  const n = decoded.length / 16;
  const step = Math.max(1, Math.floor(n / 20000));
  const axes = [[], [], []];
  for (let k = 0; k < n; k += step) for (let a = 0; a < 3; a++) axes[a].push(decoded[16 * k + a]);
  const centre = axes.map((v) => v.sort((p, q) => p - q)[Math.floor(v.length / 2)]);
  const d = [];
  for (let k = 0; k < n; k += step) d.push(Math.hypot(decoded[16 * k] - centre[0], decoded[16 * k + 1] - centre[1], decoded[16 * k + 2] - centre[2]));
  d.sort((p, q) => p - q);
  return { centre, radius: Math.max(1e-3, d[Math.floor(0.9 * (d.length - 1))]) };
}
