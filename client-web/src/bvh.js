// BVH motion in the browser: the parser (with the limits of core/src/bvh.cpp) and the retarget
// onto the SMPL-X body joints, the same method as the C++ core (names → roles, source basis from
// hips/legs/head, leg-length scale, rest-direction corrections), so a file dropped on the page
// publishes the poses `splatcast-publish --source file.bvh` would.
import { PARENTS, POSED_JOINTS } from './pose.js';

export class BvhError extends Error {}
const LIMITS = { joints: 1024, depth: 128, frames: 1000000, values: 64 << 20, bytes: 64 << 20 };
const CHANNELS = ['xposition', 'yposition', 'zposition', 'xrotation', 'yrotation', 'zrotation'];

export function parseBvh(text) {
  if (text.length > LIMITS.bytes) throw new BvhError(`bvh: ${text.length} bytes is above the browser limit of ${LIMITS.bytes}`);
  let pos = 0, line = 1;
  const skip = () => {
    while (pos < text.length && /\s/.test(text[pos])) { if (text[pos] === '\n') line++; pos++; }
  };
  const next = () => {
    skip();
    const s = pos;
    while (pos < text.length && !/\s/.test(text[pos])) pos++;
    return text.slice(s, pos);
  };
  const restOfLine = () => {
    while (pos < text.length && (text[pos] === ' ' || text[pos] === '\t')) pos++;
    const s = pos;
    while (pos < text.length && !'\n\r{'.includes(text[pos])) pos++;
    return text.slice(s, pos).trimEnd();
  };
  const expect = (word) => {
    const l = line, t = next();
    if (t.toLowerCase() !== word.toLowerCase()) throw new BvhError(`bvh line ${l}: expected '${word}', found '${t || 'end of file'}'`);
  };
  const number = (what) => {
    const l = line, t = next();
    const v = Number(t);
    if (t === '' || !Number.isFinite(v)) throw new BvhError(`bvh line ${l}: ${what} '${t}' is not a finite number`);
    return v;
  };
  const joints = [];
  let channelsPerFrame = 0;
  const readJoint = (parent, depth) => {
    if (depth > LIMITS.depth) throw new BvhError(`bvh line ${line}: hierarchy deeper than ${LIMITS.depth}`);
    if (joints.length >= LIMITS.joints) throw new BvhError(`bvh line ${line}: more than ${LIMITS.joints} joints`);
    const name = restOfLine();
    if (!name) throw new BvhError(`bvh line ${line}: joint without a name`);
    expect('{');
    expect('OFFSET');
    const offset = [number('OFFSET value'), number('OFFSET value'), number('OFFSET value')];
    expect('CHANNELS');
    const l = line;
    const count = Number(next());
    if (!(Number.isInteger(count) && count >= 0 && count <= 6)) throw new BvhError(`bvh line ${l}: CHANNELS count must be 0..6`);
    const channels = [];
    for (let c = 0; c < count; c++) {
      const t = next();
      const ch = CHANNELS.indexOf(t.toLowerCase());
      if (ch < 0) throw new BvhError(`bvh line ${line}: unknown channel '${t}' in joint '${name}'`);
      channels.push(ch);
    }
    const index = joints.length;
    joints.push({ name, parent, offset, channels, first: channelsPerFrame });
    channelsPerFrame += count;
    for (;;) {
      const ll = line, t = next();
      if (t === '}') return;
      if (t.toLowerCase() === 'joint') readJoint(index, depth + 1);
      else if (t.toLowerCase() === 'end') {
        expect('Site'); expect('{'); expect('OFFSET');
        number('OFFSET value'); number('OFFSET value'); number('OFFSET value');
        expect('}');
      } else throw new BvhError(`bvh line ${ll}: expected JOINT, End Site or '}' in joint '${name}', found '${t || 'end of file'}'`);
    }
  };
  expect('HIERARCHY');
  expect('ROOT');
  readJoint(-1, 0);
  expect('MOTION');
  expect('Frames:');
  const frames = number('frame count');
  if (!Number.isInteger(frames) || frames < 1) throw new BvhError(`bvh line ${line}: the frame count must be a whole number ≥ 1`);
  if (frames > LIMITS.frames || frames * channelsPerFrame > LIMITS.values) throw new BvhError(`bvh: ${frames} frames × ${channelsPerFrame} channels is above the limit`);
  expect('Frame');
  expect('Time:');
  const frameTime = number('Frame Time');
  if (!(frameTime > 0 && frameTime <= 10)) throw new BvhError(`bvh line ${line}: Frame Time must be in (0, 10] seconds`);
  const motion = new Float32Array(frames * channelsPerFrame);
  for (let i = 0; i < motion.length; i++) {
    skip();
    if (pos >= text.length) throw new BvhError(`bvh: truncated motion: frame ${Math.floor(i / channelsPerFrame)} of ${frames} ends early`);
    const v = number(`frame ${Math.floor(i / channelsPerFrame)} value`);
    if (Math.abs(v) > 1e7) throw new BvhError(`bvh line ${line}: a value is not a plausible number`);
    motion[i] = v;
  }
  if (next() !== '') throw new BvhError(`bvh line ${line}: more values than ${frames} frames`);
  return { joints, channelsPerFrame, frames, frameTime, motion };
}

// ---- name mapping (as core/src/bvh.cpp) ----
function analyseName(raw) {
  raw = raw.slice(raw.lastIndexOf(':') + 1);
  raw = raw.slice(raw.lastIndexOf('|') + 1);
  // Exporter prefixes: "joint_Hips", "jnt_l_knee", "DEF-thigh.L" (Rigify), "Bip01 L Thigh" (3ds Max).
  for (let stripped = true; stripped;) {
    stripped = false;
    for (const prefix of ['joint', 'jnt', 'bone', 'def', 'bip001', 'bip01']) {
      if (raw.length > prefix.length + 1 && raw.slice(0, prefix.length).toLowerCase() === prefix && '_ .-'.includes(raw[prefix.length])) {
        raw = raw.slice(prefix.length + 1);
        stripped = true;
      }
    }
  }
  const lower = raw.toLowerCase().replace(/[^a-z0-9]/g, '');
  for (const [word, side] of [['left', 'L'], ['right', 'R']]) {
    if (lower.length > word.length && lower.startsWith(word)) return { side, base: lower.slice(word.length) };
    if (lower.length > word.length && lower.endsWith(word)) return { side, base: lower.slice(0, -word.length) };
  }
  if (raw.length >= 3) {
    const sep = raw[raw.length - 2], s = raw[raw.length - 1].toLowerCase();
    if ('_. -'.includes(sep) && (s === 'l' || s === 'r')) return { side: s.toUpperCase(), base: lower.slice(0, -1) };
    const f = raw[0].toLowerCase(), n = raw[1];
    if ((f === 'l' || f === 'r') && ('_. '.includes(n) || (n >= 'A' && n <= 'Z'))) return { side: f.toUpperCase(), base: lower.slice(1) };
  }
  return { side: '', base: lower };
}
const ROLE_JOINT = { upleg: [1, 2], knee: [4, 5], ankle: [7, 8], toe: [10, 11], collar: [13, 14], upperarm: [16, 17], elbow: [18, 19], wrist: [20, 21] };
function sidedRole(b, shoulderIsCollar) {
  const is = (...names) => names.includes(b);
  if (is('upleg', 'thigh', 'hip', 'upperleg', 'legupper', 'femur', 'uparm_leg')) return 'upleg';
  if (is('leg', 'knee', 'shin', 'calf', 'lowerleg', 'leglower', 'tibia', 'lowleg')) return 'knee';
  if (is('foot', 'ankle')) return 'ankle';
  if (is('toebase', 'toe', 'toes', 'ball', 'footend')) return 'toe';
  if (is('collar', 'clavicle', 'clav')) return 'collar';
  if (b === 'shoulder') return shoulderIsCollar ? 'collar' : 'upperarm';
  if (is('arm', 'upperarm', 'shldr', 'armupper', 'humerus', 'uparm')) return 'upperarm';
  if (is('forearm', 'elbow', 'lowerarm', 'armlower', 'radius', 'lowarm')) return 'elbow';
  if (is('hand', 'wrist')) return 'wrist';
  return null;
}

// ---- 3x3 helpers (row-major arrays) ----
const I3 = () => [1, 0, 0, 0, 1, 0, 0, 0, 1];
const mul = (a, b) => { const o = new Array(9); for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) o[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c]; return o; };
const tr = (a) => [a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]];
const mv = (m, v) => [m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2], m[6] * v[0] + m[7] * v[1] + m[8] * v[2]];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const len = (a) => Math.hypot(a[0], a[1], a[2]);
const unit = (a) => { const n = len(a); return [a[0] / n, a[1] / n, a[2] / n]; };
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
function axisRot(axis, deg) {
  const a = deg * Math.PI / 180, c = Math.cos(a), s = Math.sin(a);
  if (axis === 0) return [1, 0, 0, 0, c, -s, 0, s, c];
  if (axis === 1) return [c, 0, s, 0, 1, 0, -s, 0, c];
  return [c, -s, 0, s, c, 0, 0, 0, 1];
}
// Minimal-arc rotation taking unit a onto unit b.
export function between(a, b) {
  const c = dot(a, b);
  if (c < -1 + 1e-12) {
    // 180°: any axis orthogonal to a
    let axis = cross(a, [1, 0, 0]);
    if (len(axis) < 1e-6) axis = cross(a, [0, 1, 0]);
    axis = unit(axis);
    return fromAxisAngle(axis, Math.PI);
  }
  const v = cross(a, b);
  const k = 1 / (1 + c);
  return [v[0] * v[0] * k + c, v[0] * v[1] * k - v[2], v[0] * v[2] * k + v[1],
    v[1] * v[0] * k + v[2], v[1] * v[1] * k + c, v[1] * v[2] * k - v[0],
    v[2] * v[0] * k - v[1], v[2] * v[1] * k + v[0], v[2] * v[2] * k + c];
}
function fromAxisAngle(u, a) {
  const c = Math.cos(a), s = Math.sin(a), t = 1 - c;
  return [t * u[0] * u[0] + c, t * u[0] * u[1] - s * u[2], t * u[0] * u[2] + s * u[1],
    t * u[0] * u[1] + s * u[2], t * u[1] * u[1] + c, t * u[1] * u[2] - s * u[0],
    t * u[0] * u[2] - s * u[1], t * u[1] * u[2] + s * u[0], t * u[2] * u[2] + c];
}
// Axis-angle of a rotation matrix (robust near 0 and π).
export function axisAngle(m) {
  const cos = Math.max(-1, Math.min(1, (m[0] + m[4] + m[8] - 1) / 2));
  const angle = Math.acos(cos);
  // Small angles: the antisymmetric part is sin(θ)·axis ≈ θ·axis (acos loses precision there).
  if (angle < 1e-4) return [(m[7] - m[5]) / 2, (m[2] - m[6]) / 2, (m[3] - m[1]) / 2];
  let axis;
  if (angle < Math.PI - 1e-4) {
    axis = [m[7] - m[5], m[2] - m[6], m[3] - m[1]];
  } else {
    // Near π the antisymmetric part vanishes: use the symmetric part (1 − cos) u uᵀ + cos I.
    const d = [m[0], m[4], m[8]];
    const i = d.indexOf(Math.max(...d));
    const col = [0, 1, 2].map((r) => (m[3 * r + i] + m[3 * i + r]) / 2);
    col[i] = m[4 * i] - cos;
    axis = col;
    const sign = [m[7] - m[5], m[2] - m[6], m[3] - m[1]];
    if (dot(axis, sign) < 0) axis = axis.map((x) => -x);
  }
  const u = unit(axis);
  return [u[0] * angle, u[1] * angle, u[2] * angle];
}

const scaled = (a, k) => [a[0] * k, a[1] * k, a[2] * k];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const DEG = 180 / Math.PI;
const CHILD = [3, 4, 5, 6, 7, 8, 9, 10, 11, 12, -1, -1, 15, 16, 17, -1, 18, 19, 20, 21, -1, -1];
const NAMES = ['pelvis', 'left_hip', 'right_hip', 'spine1', 'left_knee', 'right_knee', 'spine2', 'left_ankle', 'right_ankle', 'spine3',
  'left_foot', 'right_foot', 'neck', 'left_collar', 'right_collar', 'head', 'left_shoulder', 'right_shoulder', 'left_elbow',
  'right_elbow', 'left_wrist', 'right_wrist'];

// The nearest of ±X, ±Y, ±Z when v lies within 30° of it, else v normalised.
function snapToAxis(v) {
  const u = unit(v);
  let best = 0;
  for (let a = 1; a < 3; a++) if (Math.abs(u[a]) > Math.abs(u[best])) best = a;
  if (Math.abs(u[best]) < Math.cos(30 / DEG)) return { axis: u, snapped: false };
  const axis = [0, 0, 0];
  axis[best] = u[best] > 0 ? 1 : -1;
  return { axis, snapped: true };
}
const axisName = (a) => {
  for (let i = 0; i < 3; i++) if (Math.abs(Math.abs(a[i]) - 1) < 1e-12) return `${a[i] > 0 ? '+' : '-'}${'XYZ'[i]}`;
  return `(${a.map((x) => x.toFixed(2)).join(', ')})`;
};
// Columns p̂, ŝ⊥, p̂ × ŝ⊥ as a row-major matrix.
function frameOf(p, s) {
  const a = unit(p);
  const b = unit(sub(s, scaled(a, dot(s, a))));
  const c = cross(a, b);
  return [a[0], b[0], c[0], a[1], b[1], c[1], a[2], b[2], c[2]];
}
// The rotation taking the frame (primary, secondary) `from` onto `to` (as core/src/bvh.cpp).
export const alignFrames = (fp, fs, tp, ts) => mul(frameOf(tp, ts), tr(frameOf(fp, fs)));
const rotationAngle = (m) => Math.acos(Math.max(-1, Math.min(1, (m[0] + m[4] + m[8] - 1) / 2)));

// BVH -> { fps, frames: Float64Array(79)[], mapping, scale, report } on a target rest skeleton
// (55 × 3): the method of core/src/bvh.cpp — the pelvis where the legs and the spine branch, the
// root translation composed through every joint above it, up and forward from the skeleton
// snapped to the nearest axis, rest differences corrected per bone.
export function retargetBvh(bvh, targetRest) {
  const nj = bvh.joints.length;
  const names = bvh.joints.map((j) => analyseName(j.name));
  const parentOf = (j) => bvh.joints[j].parent;
  const isAncestor = (a, b) => { for (let p = parentOf(b); p >= 0; p = parentOf(p)) if (p === a) return true; return false; };
  const nameOf = (j) => bvh.joints[j].name;
  const warnings = [];
  const shoulderIsCollar = names.some((n) => n.side && ['arm', 'upperarm', 'shldr', 'armupper', 'uparm'].includes(n.base));
  const src = new Array(POSED_JOINTS).fill(-1);
  for (let i = 0; i < nj; i++) {
    const n = names[i];
    if (n.side) {
      const role = sidedRole(n.base, shoulderIsCollar);
      if (role) {
        const slot = ROLE_JOINT[role][n.side === 'L' ? 0 : 1];
        if (src[slot] < 0) src[slot] = i;
      }
    } else if (['neck', 'neck1', 'neck01'].includes(n.base) && src[12] < 0) src[12] = i;
    else if (n.base === 'head' && src[15] < 0) src[15] = i;
  }
  for (const need of [1, 2, 15]) {
    if (src[need] < 0) throw new BvhError(`bvh retarget: no joint recognised as ${NAMES[need]} (rig joint names not understood; the legs and the head are needed)`);
  }
  let pelvis = src[1];
  while (pelvis >= 0 && !isAncestor(pelvis, src[2])) pelvis = parentOf(pelvis);
  if (pelvis < 0) throw new BvhError(`bvh retarget: the upper legs '${nameOf(src[1])}' and '${nameOf(src[2])}' share no joint above them`);
  if (!isAncestor(pelvis, src[15])) throw new BvhError(`bvh retarget: the head '${nameOf(src[15])}' is not below '${nameOf(pelvis)}', where the legs branch: no pelvis to retarget from`);
  src[0] = pelvis;
  if (src[12] >= 0 && !(isAncestor(pelvis, src[12]) && isAncestor(src[12], src[15]))) {
    warnings.push(`'${nameOf(src[12])}' looks like a neck but is not between the pelvis and the head: not used`);
    src[12] = -1;
  }
  const top = src[12] >= 0 ? src[12] : src[15];
  const spine = [];
  for (let j = parentOf(top); j !== pelvis; j = parentOf(j)) spine.unshift(j);
  if (!spine.length) throw new BvhError(`bvh retarget: no spine joint between the pelvis '${nameOf(pelvis)}' and the ${src[12] >= 0 ? 'neck' : 'head'} '${nameOf(top)}'`);
  const k = spine.length;
  src[3] = spine[0];
  src[6] = spine[k <= 2 ? 0 : Math.floor((k - 1) / 2)];
  src[9] = spine[k - 1];
  for (let j = 1; j < POSED_JOINTS; j++) {
    const sj = src[j];
    if (sj < 0 || j === 3 || j === 6 || j === 9) continue;
    let above = PARENTS[j];
    while (above >= 0 && src[above] < 0) above = PARENTS[above];
    if (above >= 0 && !isAncestor(src[above], sj)) {
      warnings.push(`'${nameOf(sj)}' (as ${NAMES[j]}) is not below '${nameOf(src[above])}': not used`);
      src[j] = -1;
    }
  }
  const abovePelvis = [];
  for (let p = parentOf(pelvis); p >= 0; p = parentOf(p)) abovePelvis.unshift(p);

  const rest = [];
  for (const j of bvh.joints) rest.push(j.parent < 0 ? [0, 0, 0] : add(rest[j.parent], j.offset));
  const restOf = (s) => rest[src[s]];
  const tgt = (j) => [targetRest[3 * j], targetRest[3 * j + 1], targetRest[3 * j + 2]];
  const haveFeet = src[7] >= 0 && src[8] >= 0;
  const bottom = haveFeet ? scaled(add(restOf(7), restOf(8)), 0.5) : restOf(0);
  const upRaw = sub(restOf(15), bottom);
  let leftRaw = sub(restOf(1), restOf(2));
  if (len(upRaw) < 1e-9 || len(leftRaw) < 1e-9 || !upRaw.every(Number.isFinite)) throw new BvhError('bvh retarget: degenerate rest pose (the legs, feet and head coincide)');
  const up = snapToAxis(upRaw);
  let upS = up.axis;
  leftRaw = sub(leftRaw, scaled(upS, dot(leftRaw, upS)));
  if (len(leftRaw) < 1e-9) throw new BvhError('bvh retarget: degenerate rest pose (the upper legs lie along the up axis)');
  const left = snapToAxis(leftRaw);
  let leftS = left.snapped && Math.abs(dot(left.axis, upS)) <= 1e-9 ? left.axis : unit(leftRaw);
  if (!up.snapped || !left.snapped) {
    const u = unit(upRaw);
    warnings.push(`low confidence: the rig's up (${u.map((x) => x.toFixed(2)).join(', ')}) or left is more than 30° from every axis`);
  }

  // The source world's rotations and positions at frame f (every joint).
  const global = new Array(nj), position = new Array(nj);
  const forwardKinematics = (f) => {
    const base = f * bvh.channelsPerFrame;
    for (let i = 0; i < nj; i++) {
      const j = bvh.joints[i];
      let local = I3();
      const t = [...j.offset];
      j.channels.forEach((ch, c) => {
        const v = bvh.motion[base + j.first + c];
        if (ch < 3) t[ch] = v;
        else local = mul(local, axisRot(ch - 3, v));
      });
      if (j.parent < 0) {
        global[i] = local;
        position[i] = t;
      } else {
        global[i] = mul(global[j.parent], local);
        position[i] = add(position[j.parent], mv(global[j.parent], t));
      }
    }
  };
  // Up as the body moves (feet to head over up to 200 frames, snapped): where it disagrees with
  // the rest pose's, the rest lies and the motion decides; left from the hips at the first frame.
  if (bvh.frames > 0) {
    let upSum = [0, 0, 0], leftFirst = [0, 0, 0];
    const at = (s) => position[src[s]];
    const step = Math.max(1, Math.floor(bvh.frames / 200));
    for (let f = 0; f < bvh.frames; f += step) {
      forwardKinematics(f);
      const bottomNow = haveFeet ? scaled(add(at(7), at(8)), 0.5) : at(0);
      const u = sub(at(15), bottomNow);
      if (len(u) > 1e-9 && u.every(Number.isFinite)) upSum = add(upSum, unit(u));
      if (f === 0) leftFirst = sub(at(1), at(2));
    }
    const moving = len(upSum) > 1e-9 ? snapToAxis(upSum) : { axis: upS, snapped: false };
    const leftFlat = sub(leftFirst, scaled(moving.axis, dot(leftFirst, moving.axis)));
    if (moving.snapped && dot(moving.axis, upS) < 0.5 && leftFlat.every(Number.isFinite) && len(leftFlat) > 1e-9) {
      warnings.push(`the rest pose lies along ${axisName(upS)} but the motion stands along ${axisName(moving.axis)}: up and facing taken from the motion (feet lowest, head highest over the clip; the hips at the first frame)`);
      upS = moving.axis;
      const l = snapToAxis(leftFlat);
      leftS = l.snapped && Math.abs(dot(l.axis, upS)) <= 1e-9 ? l.axis : unit(leftFlat);
    }
  }
  const fwd = cross(leftS, upS);
  // w maps the source basis (columns left, up, forward) onto +X, +Y, +Z: its rows are those vectors.
  const w = [...leftS, ...upS, ...fwd];
  const wt = tr(w);
  const legLen = (p) => len(sub(p(1), p(4))) + len(sub(p(4), p(7)));
  let scale = 0;
  if (src[4] >= 0 && src[7] >= 0) {
    const s = legLen(restOf);
    if (s > 1e-9) scale = legLen(tgt) / s;
  }
  if (scale === 0) scale = len(sub(tgt(15), tgt(0))) / len(sub(restOf(15), restOf(0)));

  const mapped = (j) => src[j] >= 0;
  const sourceDir = (from, to) => mv(w, sub(restOf(to), restOf(from)));
  const correction = [];
  for (let j = 0; j < POSED_JOINTS; j++) {
    const parent = PARENTS[j];
    correction[j] = parent < 0 ? I3() : correction[parent];
    const c = CHILD[j];
    if (c < 0 || !mapped(j) || !mapped(c) || src[c] === src[j]) continue;
    const ds = sourceDir(j, c), dt = sub(tgt(c), tgt(j));
    if (len(ds) < 1e-9 || len(dt) < 1e-9) continue;
    let across = null;
    if (j === 0) across = [1, 2];
    if (j === 9) across = mapped(13) && mapped(14) ? [13, 14] : [16, 17];
    if (across && mapped(across[0]) && mapped(across[1])) {
      const as = sourceDir(across[1], across[0]), at = sub(tgt(across[0]), tgt(across[1]));
      if (len(cross(as, ds)) > 1e-9 * len(as) * len(ds) && len(cross(at, dt)) > 1e-9 * len(at) * len(dt)) {
        correction[j] = alignFrames(dt, at, ds, as);
        continue;
      }
    }
    correction[j] = between(unit(dt), unit(ds));
  }
  let armDrop = 0, elbowBend = 0;
  for (let side = 0; side < 2; side++) {
    const shoulder = 16 + side, elbow = 18 + side, wrist = 20 + side;
    if (mapped(shoulder) && mapped(elbow)) {
      const d = unit(sourceDir(shoulder, elbow));
      armDrop = Math.max(armDrop, Math.asin(Math.max(-1, Math.min(1, -d[1]))) * DEG);
      if (mapped(wrist)) elbowBend = Math.max(elbowBend, Math.acos(Math.max(-1, Math.min(1, dot(d, unit(sourceDir(elbow, wrist)))))) * DEG);
    }
  }
  const pelvisTilt = rotationAngle(correction[0]) * DEG;
  if (armDrop > 20 || elbowBend > 20 || pelvisTilt > 15) {
    warnings.push(`rest pose is not a T-pose (upper arms ${armDrop.toFixed(0)}° below horizontal, elbows bent ${elbowBend.toFixed(0)}°, pelvis tilted ${pelvisTilt.toFixed(0)}°): corrected per bone`);
  }
  const unmapped = NAMES.filter((_, j) => !mapped(j));
  if (unmapped.length) warnings.push(`joints unmapped (they follow their parent): ${unmapped.join(', ')}`);

  const frames = [];
  let firstRoot = [0, 0, 0];
  let absoluteHeight = true;
  const pelvisHeight = tgt(0)[1];
  for (let f = 0; f < bvh.frames; f++) {
    forwardKinematics(f);
    const rootPos = scaled(mv(w, position[pelvis]), scale);
    if (f === 0) {
      firstRoot = rootPos;
      absoluteHeight = rootPos[1] > 0.3 * pelvisHeight && rootPos[1] < 1.7 * pelvisHeight;
    }
    const p = new Float64Array(79);
    p[0] = Math.fround(rootPos[0] - firstRoot[0]);
    p[1] = Math.fround(absoluteHeight ? rootPos[1] - pelvisHeight : rootPos[1] - firstRoot[1]);
    p[2] = Math.fround(rootPos[2] - firstRoot[2]);
    const gt = [];
    for (let j = 0; j < POSED_JOINTS; j++) {
      const parent = PARENTS[j];
      gt[j] = src[j] < 0 ? gt[parent] : mul(mul(mul(w, global[src[j]]), wt), correction[j]);
      const local = parent < 0 ? gt[0] : mul(tr(gt[parent]), gt[j]);
      const aa = axisAngle(local);
      const o = j === 0 ? 3 : 6 + 3 * (j - 1);
      for (let a = 0; a < 3; a++) p[o + a] = Math.fround(aa[a]);
    }
    frames.push(p);
  }
  const mapping = src.map((s, j) => [j, s >= 0 ? bvh.joints[s].name : null]);
  const report = { pelvis: nameOf(pelvis), abovePelvis: abovePelvis.map(nameOf), upAxis: axisName(upS), armDrop, pelvisTilt, warnings };
  return { fps: 1 / bvh.frameTime, frames, mapping, scale, report };
}
