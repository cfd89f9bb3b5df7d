// Body landmarks → the 79 pose parameters in the browser: the twin of mocap/src/landmarks.cpp
// (the same landmark model, conventions, limits, gating and One Euro filter), checked against the
// C++ solver on one shared fixture set (tests/web/unit.test.mjs, written by make_landmark_fixtures).
// Landmarks: MediaPipe Pose's 33, in our world frame (metres, +Y up, facing +Z), each
// { x, y, z, visibility }.
import { alignFrames as align, axisAngle, between as betweenUnits } from './bvh.js';
import { rodrigues } from './pose.js';

export const POSE_LANDMARKS = 33;
export const L = {
  nose: 0, leftEyeInner: 1, leftEye: 2, leftEyeOuter: 3, rightEyeInner: 4, rightEye: 5, rightEyeOuter: 6,
  leftEar: 7, rightEar: 8, mouthLeft: 9, mouthRight: 10, leftShoulder: 11, rightShoulder: 12, leftElbow: 13,
  rightElbow: 14, leftWrist: 15, rightWrist: 16, leftPinky: 17, rightPinky: 18, leftIndex: 19, rightIndex: 20,
  leftThumb: 21, rightThumb: 22, leftHip: 23, rightHip: 24, leftKnee: 25, rightKnee: 26, leftAnkle: 27,
  rightAnkle: 28, leftHeel: 29, rightHeel: 30, leftFootIndex: 31, rightFootIndex: 32,
};
const PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19];
const DEG = Math.PI / 180;

// The landmark model (as core's rest frame: left +X): attached points and the joints that are landmarks.
const ATTACHED = [
  [L.nose, 15, [0, 0.02, 0.10]], [L.leftEyeInner, 15, [0.015, 0.05, 0.09]], [L.leftEye, 15, [0.032, 0.05, 0.085]],
  [L.leftEyeOuter, 15, [0.045, 0.05, 0.075]], [L.rightEyeInner, 15, [-0.015, 0.05, 0.09]], [L.rightEye, 15, [-0.032, 0.05, 0.085]],
  [L.rightEyeOuter, 15, [-0.045, 0.05, 0.075]], [L.leftEar, 15, [0.075, 0.03, 0]], [L.rightEar, 15, [-0.075, 0.03, 0]],
  [L.mouthLeft, 15, [0.025, -0.02, 0.09]], [L.mouthRight, 15, [-0.025, -0.02, 0.09]], [L.leftIndex, 20, [0.09, 0, 0.02]],
  [L.rightIndex, 21, [-0.09, 0, 0.02]], [L.leftPinky, 20, [0.08, 0, -0.035]], [L.rightPinky, 21, [-0.08, 0, -0.035]],
  [L.leftThumb, 20, [0.04, -0.01, 0.045]], [L.rightThumb, 21, [-0.04, -0.01, 0.045]], [L.leftHeel, 7, [0, -0.06, -0.05]],
  [L.rightHeel, 8, [0, -0.06, -0.05]], [L.leftFootIndex, 10, [0, -0.02, 0.07]], [L.rightFootIndex, 11, [0, -0.02, 0.07]],
];
const JOINT_LANDMARKS = [[L.leftShoulder, 16], [L.rightShoulder, 17], [L.leftElbow, 18], [L.rightElbow, 19], [L.leftWrist, 20],
  [L.rightWrist, 21], [L.leftHip, 1], [L.rightHip, 2], [L.leftKnee, 4], [L.rightKnee, 5], [L.leftAnkle, 7], [L.rightAnkle, 8]];
const MAX_ANGLE = [180, 130, 130, 40, 150, 150, 40, 60, 60, 40, 30, 30, 60, 30, 30, 60, 170, 170, 150, 150, 90, 90].map((d) => d * DEG);
const MAX_FLEXION = 155 * DEG;

// Vectors and row-major 3x3 matrices.
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, k) => [a[0] * k, a[1] * k, a[2] * k];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const len = (a) => Math.hypot(a[0], a[1], a[2]);
const unit = (a) => scale(a, 1 / len(a));
const mid = (a, b) => scale(add(a, b), 0.5);
const I3 = () => [1, 0, 0, 0, 1, 0, 0, 0, 1];
const mul = (a, b) => {
  const o = new Array(9);
  for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) o[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
  return o;
};
const tr = (m) => [m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]];
const mv = (m, v) => [m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2], m[6] * v[0] + m[7] * v[1] + m[8] * v[2]];
const fromAa = (w) => rodrigues(w[0], w[1], w[2]);
const axisRotation = (axis, angle) => { const u = unit(axis); return fromAa(scale(u, angle)); };
const fraction = (m, f) => fromAa(scale(axisAngle(m), f));
const capped = (m, max) => { const w = axisAngle(m); const a = len(w); return a > max ? fromAa(scale(w, max / a)) : m; };
const angleBetween = (a, b) => Math.atan2(len(cross(a, b)), dot(a, b));
const pairOk = (a, b) => { const na = len(a), nb = len(b); return na > 1e-6 && nb > 1e-6 && len(cross(a, b)) > 0.05 * na * nb; };
// The minimal-arc rotation taking a onto b (any lengths).
const between = (a, b) => betweenUnits(unit(a), unit(b));
// Re-orthonormalises a rotation (through its axis-angle).
const clean = (m) => fromAa(axisAngle(m));

function hingeFlexion(d0, f0, axis0, d, f, maxFlexion) {
  const target = angleBetween(d, f);
  const g = (t) => angleBetween(d0, mv(axisRotation(axis0, t), f0)) - target;
  const steps = 90;
  let best = 0, bestErr = Math.abs(g(0)), lo = 0, hi = 0, bracket = false, prev = g(0);
  for (let i = 1; i <= steps; i++) {
    const t = maxFlexion * i / steps;
    const v = g(t);
    if (Math.abs(v) < bestErr) { best = t; bestErr = Math.abs(v); }
    if (!bracket && (prev <= 0) !== (v <= 0)) { lo = maxFlexion * (i - 1) / steps; hi = t; bracket = true; }
    prev = v;
  }
  if (!bracket) return best;
  let glo = g(lo);
  for (let it = 0; it < 50; it++) {
    const m = 0.5 * (lo + hi), gm = g(m);
    if ((gm <= 0) === (glo <= 0)) { lo = m; glo = gm; } else hi = m;
  }
  return 0.5 * (lo + hi);
}

// One Euro filter on one value (Casiez et al. 2012).
export class OneEuroFilter {
  constructor(minCutoff, beta, dCutoff) { Object.assign(this, { minCutoff, beta, dCutoff, have: false, value: 0, derivative: 0 }); }
  filter(value, dt) {
    if (!this.have || !(dt > 0)) { this.have = true; this.value = value; this.derivative = 0; return value; }
    const alpha = (cutoff) => 1 / (1 + 1 / (2 * Math.PI * cutoff) / dt);
    this.derivative += alpha(this.dCutoff) * ((value - this.value) / dt - this.derivative);
    this.value += alpha(this.minCutoff + this.beta * Math.abs(this.derivative)) * (value - this.value);
    return this.value;
  }
}

export const defaultSolverOptions = () => ({
  minVisibility: 0.5, restTimeConstant: 1.0, filter: true, filterMinCutoff: 1.0, filterBeta: 8.0, filterDerivativeCutoff: 1.0,
  translate: true, jointLimits: true, maxLandmarkDistance: 5.0,
});

export class LandmarkSolver {
  // jointRest: the avatar's 55 × 3 rest joints (any indexable of 165 numbers).
  constructor(jointRest, options = {}) {
    this.options = { ...defaultSolverOptions(), ...options };
    this.rest = [];
    for (let j = 0; j < 55; j++) this.rest.push([jointRest[3 * j], jointRest[3 * j + 1], jointRest[3 * j + 2]]);
    this.restLandmarks = new Array(POSE_LANDMARKS);
    for (const [l, j] of JOINT_LANDMARKS) this.restLandmarks[l] = this.rest[j];
    for (const [l, j, o] of ATTACHED) this.restLandmarks[l] = add(this.rest[j], o);
    this.reset();
  }

  reset() {
    this.local = Array.from({ length: 22 }, I3);
    this.translation = [0, 0, 0];
    const o = this.options;
    this.filters = Array.from({ length: 3 * POSE_LANDMARKS }, () => new OneEuroFilter(o.filterMinCutoff, o.filterBeta, o.filterDerivativeCutoff));
  }

  // One frame, dt seconds after the previous (0 for the first): a Float64Array(79) that always
  // holds finite values; the report says what was used and what is held.
  solve(landmarks, dt) {
    const o = this.options;
    if (!Number.isFinite(dt) || dt < 0) dt = 0;
    const finite = (l) => l && Number.isFinite(l.x) && Number.isFinite(l.y) && Number.isFinite(l.z) && Number.isFinite(l.visibility);
    const lh = landmarks[L.leftHip], rh = landmarks[L.rightHip];
    const hipsSeen = finite(lh) && finite(rh) && lh.visibility >= o.minVisibility && rh.visibility >= o.minVisibility;
    const centre = hipsSeen ? mid([lh.x, lh.y, lh.z], [rh.x, rh.y, rh.z]) : [0, 0, 0];
    const ok = new Array(POSE_LANDMARKS).fill(false);
    const P = new Array(POSE_LANDMARKS);
    const report = { landmarksUsed: 0, bodyFound: false, heldJoints: [], confidence: 0 };
    let visibilitySum = 0;
    for (let i = 0; i < POSE_LANDMARKS; i++) {
      const l = landmarks[i];
      const p = finite(l) ? [l.x, l.y, l.z] : null;
      ok[i] = hipsSeen && p !== null && l.visibility >= o.minVisibility && len(sub(p, centre)) <= o.maxLandmarkDistance;
      if (!ok[i]) continue;
      report.landmarksUsed++;
      visibilitySum += Math.min(1, l.visibility);
      P[i] = o.filter ? p.map((v, a) => this.filters[3 * i + a].filter(v, dt)) : p;
    }
    report.bodyFound = hipsSeen && ok[L.leftHip] && ok[L.rightHip];
    report.confidence = report.landmarksUsed ? visibilitySum / report.landmarksUsed : 0;
    const R0 = (i) => this.restLandmarks[i];
    const J = (j) => this.rest[j];
    const all = (...ids) => ids.every((i) => ok[i]);
    const solved = new Array(22).fill(null), targetGlobal = new Array(22).fill(null), directionOnly = new Array(22).fill(null);
    if (report.bodyFound) {
      const hipMid = mid(P[L.leftHip], P[L.rightHip]), hipMid0 = mid(R0(L.leftHip), R0(L.rightHip));
      const across = sub(P[L.leftHip], P[L.rightHip]), across0 = sub(R0(L.leftHip), R0(L.rightHip));
      const shoulders = all(L.leftShoulder, L.rightShoulder);
      let pelvis, chest;
      if (shoulders) {
        const sh = mid(P[L.leftShoulder], P[L.rightShoulder]), sh0 = mid(R0(L.leftShoulder), R0(L.rightShoulder));
        pelvis = align(across0, sub(sh0, hipMid0), across, sub(sh, hipMid));
        chest = align(sub(R0(L.leftShoulder), R0(L.rightShoulder)), sub(sh0, hipMid0), sub(P[L.leftShoulder], P[L.rightShoulder]), sub(sh, hipMid));
        const third = fraction(mul(tr(pelvis), chest), 1 / 3);
        solved[3] = solved[6] = solved[9] = third;
      } else {
        pelvis = align(across0, [0, 1, 0], across, mv(this.local[0], [0, 1, 0]));
        chest = pelvis;
      }
      targetGlobal[0] = pelvis;
      solved[13] = solved[14] = solved[10] = solved[11] = I3();
      if (o.translate) this.translation = sub(sub(hipMid, J(0)), mv(pelvis, sub(hipMid0, J(0))));
      if (shoulders && all(L.nose, L.leftEar, L.rightEar)) {
        const earMid = mid(P[L.leftEar], P[L.rightEar]), earMid0 = mid(R0(L.leftEar), R0(L.rightEar));
        const head = align(sub(R0(L.leftEar), R0(L.rightEar)), sub(R0(L.nose), earMid0), sub(P[L.leftEar], P[L.rightEar]), sub(P[L.nose], earMid));
        solved[12] = solved[15] = fraction(mul(tr(chest), head), 0.5);
      }
      const limbs = [[1, 4, 7, L.leftHip, L.leftKnee, L.leftAnkle, [1, 0, 0]], [2, 5, 8, L.rightHip, L.rightKnee, L.rightAnkle, [1, 0, 0]],
        [16, 18, 20, L.leftShoulder, L.leftElbow, L.leftWrist, [0, -1, 0]], [17, 19, 21, L.rightShoulder, L.rightElbow, L.rightWrist, [0, 1, 0]]];
      for (const [upper, lower, end, lu, ll, le, axis0] of limbs) {
        if (!all(lu, ll, le)) continue;
        const d = sub(P[ll], P[lu]), f = sub(P[le], P[ll]);
        const d0 = sub(J(lower), J(upper)), f0 = sub(J(end), J(lower));
        if (len(d) < 1e-6 || len(f) < 1e-6) continue;
        let theta = hingeFlexion(d0, f0, axis0, d, f, MAX_FLEXION);
        if (o.jointLimits) theta = Math.max(0, Math.min(MAX_FLEXION, theta));
        const hinge = axisRotation(axis0, theta);
        solved[lower] = hinge;
        const bent0 = mv(hinge, f0);
        if (pairOk(d0, bent0) && pairOk(d, f)) targetGlobal[upper] = align(d0, bent0, d, f);
        else directionOnly[upper] = [d, d0];
      }
      const hand = (w, i, p) => align(sub(mid(R0(i), R0(p)), R0(w)), sub(R0(i), R0(p)), sub(mid(P[i], P[p]), P[w]), sub(P[i], P[p]));
      if (all(L.leftWrist, L.leftIndex, L.leftPinky)) targetGlobal[20] = hand(L.leftWrist, L.leftIndex, L.leftPinky);
      if (all(L.rightWrist, L.rightIndex, L.rightPinky)) targetGlobal[21] = hand(L.rightWrist, L.rightIndex, L.rightPinky);
      const foot = (a, h, t) => align(sub(R0(t), R0(h)), sub(R0(a), R0(h)), sub(P[t], P[h]), sub(P[a], P[h]));
      if (all(L.leftAnkle, L.leftHeel, L.leftFootIndex)) targetGlobal[7] = foot(L.leftAnkle, L.leftHeel, L.leftFootIndex);
      if (all(L.rightAnkle, L.rightHeel, L.rightFootIndex)) targetGlobal[8] = foot(L.rightAnkle, L.rightHeel, L.rightFootIndex);
    }
    const ease = o.restTimeConstant > 0 ? 1 - Math.exp(-dt / o.restTimeConstant) : 1;
    const global = new Array(22);
    for (let j = 0; j < 22; j++) {
      const parentGlobal = PARENTS[j] < 0 ? I3() : global[PARENTS[j]];
      let local = solved[j];
      if (targetGlobal[j]) local = mul(tr(parentGlobal), targetGlobal[j]);
      else if (directionOnly[j]) {
        const held = mul(parentGlobal, this.local[j]);
        local = mul(tr(parentGlobal), mul(between(mv(held, directionOnly[j][1]), directionOnly[j][0]), held));
      }
      let chosen;
      if (local) chosen = o.jointLimits && j > 0 ? capped(local, MAX_ANGLE[j]) : local;
      else {
        chosen = fraction(this.local[j], 1 - ease);
        if (report.bodyFound) report.heldJoints.push(j);
      }
      chosen = clean(chosen);
      this.local[j] = chosen;
      global[j] = mul(parentGlobal, chosen);
    }
    if (!report.bodyFound) for (let j = 0; j < 22; j++) report.heldJoints.push(j);
    const pose = new Float64Array(79);
    for (let a = 0; a < 3; a++) pose[a] = Math.fround(o.translate ? this.translation[a] : 0);
    for (let j = 0; j < 22; j++) {
      const w = axisAngle(this.local[j]);
      const base = j === 0 ? 3 : 6 + 3 * (j - 1);
      for (let a = 0; a < 3; a++) pose[base + a] = Math.fround(w[a]);
    }
    this.report = report;
    return pose;
  }
}
