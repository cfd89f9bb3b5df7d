// The built-in procedural motions of core/src/motion.cpp (walk, wave, squat, idle), so a browser
// tab can become a publishing participant without a file.
import { axisAngle } from './bvh.js';

const TWO_PI = 2 * Math.PI;
const rx = (a) => [1, 0, 0, 0, Math.cos(a), -Math.sin(a), 0, Math.sin(a), Math.cos(a)];
const ry = (a) => [Math.cos(a), 0, Math.sin(a), 0, 1, 0, -Math.sin(a), 0, Math.cos(a)];
const rz = (a) => [Math.cos(a), -Math.sin(a), 0, Math.sin(a), Math.cos(a), 0, 0, 0, 1];
const mul = (a, b) => { const o = new Array(9); for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) o[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c]; return o; };

function set(p, joint, m) {
  const w = axisAngle(m);
  const o = joint === 0 ? 3 : 6 + 3 * (joint - 1);
  for (let a = 0; a < 3; a++) p[o + a] = Math.fround(w[a]);
}
const J = { pelvis: 0, lhip: 1, rhip: 2, spine1: 3, lknee: 4, rknee: 5, spine2: 6, lankle: 7, rankle: 8, spine3: 9, neck: 12, head: 15,
  lshoulder: 16, rshoulder: 17, lelbow: 18, relbow: 19, lwrist: 20, rwrist: 21 };

const MOTIONS = {
  walk(t, p) {
    const phi = TWO_PI * t / 1.1, s = Math.sin(phi), c = Math.cos(phi);
    set(p, J.lhip, rx(-0.45 * s)); set(p, J.rhip, rx(0.45 * s));
    set(p, J.lknee, rx(0.1 + 0.65 * Math.max(0, c))); set(p, J.rknee, rx(0.1 + 0.65 * Math.max(0, -c)));
    set(p, J.lankle, rx(-0.15 * s)); set(p, J.rankle, rx(0.15 * s));
    set(p, J.lshoulder, mul(rx(0.35 * s), rz(-1.2))); set(p, J.rshoulder, mul(rx(-0.35 * s), rz(1.2)));
    set(p, J.lelbow, ry(-0.35 - 0.2 * Math.max(0, s))); set(p, J.relbow, ry(0.35 + 0.2 * Math.max(0, -s)));
    set(p, J.spine1, ry(0.08 * s)); set(p, J.pelvis, ry(-0.06 * s));
    p[1] = Math.fround(-0.02 + 0.015 * Math.cos(2 * phi));
  },
  wave(t, p) {
    const phi = TWO_PI * t;
    set(p, J.lshoulder, rz(-1.25)); set(p, J.lelbow, ry(-0.25)); set(p, J.rshoulder, rz(-0.35));
    set(p, J.relbow, rz(-1.5 + 0.45 * Math.sin(phi))); set(p, J.rwrist, rz(0.25 * Math.sin(phi + 0.5)));
    set(p, J.head, mul(ry(0.15 * Math.sin(0.5 * phi)), rx(0.08))); set(p, J.spine2, rz(0.05 * Math.sin(phi)));
    p[69] = Math.fround(0.5 + 0.5 * Math.sin(3 * phi));
    p[70] = Math.fround(0.3 * Math.sin(2 * phi));
  },
  squat(t, p) {
    const s = 0.5 - 0.5 * Math.cos(TWO_PI * t / 2);
    set(p, J.lhip, rx(-1.25 * s)); set(p, J.rhip, rx(-1.25 * s)); set(p, J.lknee, rx(2 * s)); set(p, J.rknee, rx(2 * s));
    set(p, J.lankle, rx(-0.7 * s)); set(p, J.rankle, rx(-0.7 * s)); set(p, J.spine1, rx(0.35 * s));
    set(p, J.lshoulder, mul(ry(-1.3 * s), rz(-1.2 * (1 - s)))); set(p, J.rshoulder, mul(ry(1.3 * s), rz(1.2 * (1 - s))));
    set(p, J.lelbow, ry(-1.6 * s)); set(p, J.relbow, ry(1.6 * s));
    p[1] = Math.fround(-0.36 * s);
    p[2] = Math.fround(-0.08 * s);
  },
  idle(t, p) {
    const b = Math.sin(TWO_PI * t / 3.5);
    set(p, J.lshoulder, rz(-1.2 - 0.03 * b)); set(p, J.rshoulder, rz(1.2 + 0.03 * b));
    set(p, J.lelbow, ry(-0.15)); set(p, J.relbow, ry(0.15)); set(p, J.spine3, rx(0.03 * b));
    set(p, J.neck, ry(0.1 * Math.sin(TWO_PI * t / 6)));
  },
};

export const MOTION_NAMES = Object.keys(MOTIONS);

// The pose of motion `name` at time t seconds.
export function motionPose(name, t) {
  const fn = MOTIONS[name];
  if (!fn) throw new Error(`motion: unknown procedural motion '${name}' (${MOTION_NAMES.join(', ')})`);
  const p = new Float64Array(79);
  fn(t, p);
  return p;
}
