// The 79 pose parameters (DESIGN.md §3): wire packing, forward kinematics (in double, as the C++
// core does) and interpolation between frames (slerp per joint rotation).
export const POSE_SIZE = 79;
export const POSE_BYTES = 12 + 76 * 2;   // root translation 3 × f32, then 76 × f16 (little-endian)
export const NUM_JOINTS = 55;
export const POSED_JOINTS = 22;          // pelvis + the 21 body joints; 22..54 keep their rest rotation
export const PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15, 15, 20, 25, 26,
  20, 28, 29, 20, 31, 32, 20, 34, 35, 20, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50, 21, 52, 53];
export const JOINT_NAMES = ['pelvis', 'left_hip', 'right_hip', 'spine1', 'left_knee', 'right_knee', 'spine2', 'left_ankle',
  'right_ankle', 'spine3', 'left_foot', 'right_foot', 'neck', 'left_collar', 'right_collar', 'head', 'left_shoulder',
  'right_shoulder', 'left_elbow', 'right_elbow', 'left_wrist', 'right_wrist'];

const f32 = new Float32Array(1);
const u32 = new Uint32Array(f32.buffer);

export function halfToFloat(h) {
  const s = h & 0x8000 ? -1 : 1;
  const e = (h >> 10) & 0x1f;
  const m = h & 0x3ff;
  if (e === 0) return s * m * 2 ** -24;
  if (e === 31) return m ? NaN : s * Infinity;
  return s * (1 + m / 1024) * 2 ** (e - 15);
}

// Round to nearest even, as the C++ float_to_half does (overflow to ±inf, subnormals kept).
export function floatToHalf(x) {
  f32[0] = x;
  const bits = u32[0];
  const sign = (bits >>> 16) & 0x8000;
  const exp = (bits >>> 23) & 0xff;
  let mant = bits & 0x7fffff;
  if (exp === 0xff) return sign | 0x7c00 | (mant ? 0x200 : 0);
  let e = exp - 127 + 15;
  if (e >= 31) return sign | 0x7c00;
  if (e <= 0) {
    if (e < -10) return sign;
    mant |= 0x800000;
    const shift = 14 - e;
    let h = mant >>> shift;
    const rest = mant & ((1 << shift) - 1);
    const half = 1 << (shift - 1);
    if (rest > half || (rest === half && (h & 1))) h++;
    return sign | h;
  }
  let h = (e << 10) | (mant >>> 13);
  const rest = mant & 0x1fff;
  if (rest > 0x1000 || (rest === 0x1000 && (h & 1))) h++;
  return sign | h;
}

// 164 wire bytes -> Float64Array(79). Throws on a wrong length or a non-finite value.
export function decodePose(bytes) {
  if (bytes.length !== POSE_BYTES) throw new Error(`pose: ${bytes.length} bytes (need ${POSE_BYTES})`);
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const pose = new Float64Array(POSE_SIZE);
  for (let i = 0; i < 3; i++) pose[i] = dv.getFloat32(4 * i, true);
  for (let i = 0; i < 76; i++) pose[3 + i] = halfToFloat(dv.getUint16(12 + 2 * i, true));
  for (const v of pose) if (!Number.isFinite(v)) throw new Error('pose: a value is not finite');
  return pose;
}

export function encodePose(pose) {
  const out = new Uint8Array(POSE_BYTES);
  const dv = new DataView(out.buffer);
  for (let i = 0; i < 3; i++) dv.setFloat32(4 * i, pose[i], true);
  for (let i = 0; i < 76; i++) dv.setUint16(12 + 2 * i, floatToHalf(pose[3 + i]), true);
  return out;
}

export const restPose = () => new Float64Array(POSE_SIZE);

// Rodrigues: a row-major 3x3 of an axis-angle (identity below 1e-8 rad).
export function rodrigues(x, y, z) {
  const angle = Math.hypot(x, y, z);
  if (angle < 1e-8) return [1, 0, 0, 0, 1, 0, 0, 0, 1];
  const ax = x / angle, ay = y / angle, az = z / angle;
  const s = Math.sin(angle), c1 = 1 - Math.cos(angle);
  // I + s K + (1 - cos) K², K the cross-product matrix of the axis
  return [
    1 + c1 * (-ay * ay - az * az), -s * az + c1 * ax * ay, s * ay + c1 * ax * az,
    s * az + c1 * ax * ay, 1 + c1 * (-ax * ax - az * az), -s * ax + c1 * ay * az,
    -s * ay + c1 * ax * az, s * ax + c1 * ay * az, 1 + c1 * (-ax * ax - ay * ay),
  ];
}

const mul3 = (a, b) => {
  const o = new Array(9);
  for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) o[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
  return o;
};
const apply3 = (m, v) => [m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2], m[6] * v[0] + m[7] * v[1] + m[8] * v[2]];

// DESIGN §4 step 4: the skinning transforms A_j, written into out (Float32Array(55 × 12), row-major
// 3x4 each, the FrameInputs.skin layout). Also returns the joints' world positions (for labels).
export function forwardKinematics(pose, parents, jointRest, out) {
  const J = parents.length;
  const rot = new Array(J), pos = new Array(J);
  const world = new Array(J);
  for (let j = 0; j < J; j++) {
    const rest = [jointRest[3 * j], jointRest[3 * j + 1], jointRest[3 * j + 2]];
    let r = [1, 0, 0, 0, 1, 0, 0, 0, 1];
    if (j < POSED_JOINTS) {
      const b = j === 0 ? 3 : 6 + 3 * (j - 1);
      r = rodrigues(pose[b], pose[b + 1], pose[b + 2]);
    }
    const p = parents[j];
    if (p < 0) {
      rot[j] = r;
      pos[j] = rest;
    } else {
      const prest = [jointRest[3 * p], jointRest[3 * p + 1], jointRest[3 * p + 2]];
      rot[j] = mul3(rot[p], r);
      const d = apply3(rot[p], [rest[0] - prest[0], rest[1] - prest[1], rest[2] - prest[2]]);
      pos[j] = [d[0] + pos[p][0], d[1] + pos[p][1], d[2] + pos[p][2]];
    }
  }
  for (let j = 0; j < J; j++) {
    const l = rot[j];
    const rest = [jointRest[3 * j], jointRest[3 * j + 1], jointRest[3 * j + 2]];
    const lr = apply3(l, rest);
    for (let r = 0; r < 3; r++) {
      for (let c = 0; c < 3; c++) out[12 * j + 4 * r + c] = l[3 * r + c];
      out[12 * j + 4 * r + 3] = pos[j][r] - lr[r] + pose[r];
    }
    world[j] = [pos[j][0] + pose[0], pos[j][1] + pose[1], pos[j][2] + pose[2]];
  }
  return world;
}

// Axis-angle <-> unit quaternion (w, x, y, z).
function toQuat(x, y, z) {
  const a = Math.hypot(x, y, z);
  if (a < 1e-12) return [1, 0, 0, 0];
  const s = Math.sin(a / 2) / a;
  return [Math.cos(a / 2), x * s, y * s, z * s];
}
function fromQuat(q) {
  let [w, x, y, z] = q;
  if (w < 0) { w = -w; x = -x; y = -y; z = -z; }
  const s = Math.hypot(x, y, z);
  if (s < 1e-12) return [0, 0, 0];
  const a = 2 * Math.atan2(s, w);
  return [x / s * a, y / s * a, z / s * a];
}
function slerp(a, b, t) {
  let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  let bb = b;
  if (d < 0) { d = -d; bb = b.map((v) => -v); }
  if (d > 0.9995) {
    const q = a.map((v, i) => v + t * (bb[i] - v));
    const n = Math.hypot(...q);
    return q.map((v) => v / n);
  }
  const th = Math.acos(d), s = Math.sin(th);
  const wa = Math.sin((1 - t) * th) / s, wb = Math.sin(t * th) / s;
  return a.map((v, i) => wa * v + wb * bb[i]);
}

// The pose between a (t = 0) and b (t = 1): root and expression linear, each joint rotation slerped.
export function interpolatePose(a, b, t) {
  const out = new Float64Array(POSE_SIZE);
  for (let i = 0; i < 3; i++) out[i] = a[i] + t * (b[i] - a[i]);
  for (let j = 0; j < POSED_JOINTS; j++) {
    const o = 3 + 3 * j;
    const r = fromQuat(slerp(toQuat(a[o], a[o + 1], a[o + 2]), toQuat(b[o], b[o + 1], b[o + 2]), t));
    out[o] = r[0]; out[o + 1] = r[1]; out[o + 2] = r[2];
  }
  for (let i = 69; i < POSE_SIZE; i++) out[i] = a[i] + t * (b[i] - a[i]);
  return out;
}
