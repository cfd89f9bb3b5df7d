// The face drives the avatar's expression: MediaPipe Face Mesh's 468 landmarks (on a crop around
// the head that the body tracker found) → a few ARKit-named blendshape values in [0, 1] → the 10
// expression parameters through the same name → expression table the VMC input uses
// (mocap::default_expression_map, copied in expression_map.js and checked against
// `splatcast-publish --print-expression-map` in tests/web/unit.test.mjs): one mapping for both.
//
// Every measure is a distance between landmarks over the distance between the outer eye corners
// (rigid, ~9 cm on an adult), taken in 3D (Face Mesh's z is in the x units), so that it does not
// change with the face's size in the picture and little with its turn. Faces differ (eye shapes,
// mouth widths, brow heights), so each measure is read against the person's own neutral value,
// learnt as the tracker runs (FaceSolver: a slow average over the frames that look neutral); an
// expression is the change from it, over the change that reads as full (FACE_RANGES).
import { OneEuroFilter } from './landmarks.js';
import { DEFAULT_EXPRESSION_MAP } from './expression_map.js';

export const FACE_LANDMARKS = 468;
// Face Mesh indices ("right" is the person's right).
export const F = {
  rightEyeOuter: 33, rightEyeInner: 133, rightLidUpper: [159, 158, 160], rightLidLower: [145, 153, 144],
  leftEyeOuter: 263, leftEyeInner: 362, leftLidUpper: [386, 385, 387], leftLidLower: [374, 380, 373],
  lipUpperInner: 13, lipLowerInner: 14, mouthRight: 61, mouthLeft: 291,
  rightBrowInner: 107, leftBrowInner: 336, rightBrow: [70, 63, 105, 66, 107], leftBrow: [300, 293, 334, 296, 336],
  noseTip: 1, forehead: 10,
};

// What each blendshape reads: [the change from neutral that still reads 0, the change that reads 1].
export const FACE_RANGES = {
  jawOpen: [0.03, 0.35],            // inner lip gap / eye span, added: a wide-open mouth is ~0.4
  eyeBlink: [0.15, 0.65],           // eye opening / eye width (the "eye aspect ratio"), lost, as a fraction of neutral
  mouthSmile: [0.03, 0.15],         // a mouth corner's distance from the face's midline (the nose tip's), gained, as a fraction of neutral
  browInnerUp: [0.015, 0.07],       // inner brow height above the inner eye corner / eye span, added
  browDown: [0.01, 0.045],          // the same, lost
};
// How the neutral face is learnt: its time constant, and how far from neutral a frame may look
// (every blendshape below this) to count as neutral; a mouth more closed than the neutral one is
// the new neutral within a second (closed is a hard floor).
export const NEUTRAL_TIME_CONSTANT_S = 8;
// Frames that do not look neutral move it too, only slower: without this an expression held from
// the first faces on (or a first neutral read a little off, a blendshape just past the gate) would
// read as held for good, never fading as the solver promises.
export const HELD_TIME_CONSTANT_S = 20;
export const CLOSING_TIME_CONSTANT_S = 0.5;
export const NEUTRAL_GATE = 0.3;
// The first faces seen are averaged into the first neutral face: one first reading that is off
// (the first frames' crop, a tracker still settling) would otherwise read as a held expression
// that never counts as neutral, so the neutral face would never be learnt.
export const NEUTRAL_FIRST_FACES = 5;
export const BLENDSHAPE_NAMES = ['jawOpen', 'eyeBlinkLeft', 'eyeBlinkRight', 'mouthSmileLeft', 'mouthSmileRight', 'browInnerUp',
  'browDownLeft', 'browDownRight'];

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const len = (a) => Math.hypot(a[0], a[1], a[2]);
const ramp = (v, [at0, at1]) => Math.min(1, Math.max(0, (v - at0) / (at1 - at0)));

// The raw measures of one face (landmarks: 468 { x, y, z }, x and y in the same units — a square
// crop's normalised coordinates or pixels), or null when the face is unusable (missing, NaN,
// degenerate).
export function faceMeasures(landmarks) {
  if (!landmarks || landmarks.length < FACE_LANDMARKS) return null;
  const p = (i) => {
    const l = landmarks[i];
    return l && Number.isFinite(l.x) && Number.isFinite(l.y) && Number.isFinite(l.z ?? 0) ? [l.x, l.y, l.z ?? 0] : null;
  };
  const need = [F.rightEyeOuter, F.rightEyeInner, F.leftEyeOuter, F.leftEyeInner, F.lipUpperInner, F.lipLowerInner, F.mouthRight,
    F.mouthLeft, F.noseTip, F.forehead, ...F.rightLidUpper, ...F.rightLidLower, ...F.leftLidUpper, ...F.leftLidLower,
    ...F.rightBrow, ...F.leftBrow];
  if (!need.every((i) => p(i))) return null;
  const span = len(sub(p(F.leftEyeOuter), p(F.rightEyeOuter)));
  if (!(span > 1e-6)) return null;
  // The face's own up: forehead over nose tip, with the eye line taken out.
  const across = sub(p(F.leftEyeOuter), p(F.rightEyeOuter)).map((v) => v / span);
  let up = sub(p(F.forehead), p(F.noseTip));
  up = sub(up, across.map((v) => v * dot(up, across)));
  const upLen = len(up);
  if (!(upLen > 1e-6)) return null;
  up = up.map((v) => v / upLen);
  const eye = (outer, inner, upper, lower) => {
    const width = len(sub(p(outer), p(inner)));
    const open = upper.reduce((s, u, k) => s + len(sub(p(u), p(lower[k]))), 0) / upper.length;
    return width > 1e-6 ? open / width : NaN;
  };
  const nose = p(F.noseTip);
  const browHeight = (brow, eyeInner) => dot(sub(p(brow), p(eyeInner)), up) / span;
  const m = {
    mouthGap: len(sub(p(F.lipUpperInner), p(F.lipLowerInner))) / span,
    eyeLeft: eye(F.leftEyeOuter, F.leftEyeInner, F.leftLidUpper, F.leftLidLower),
    eyeRight: eye(F.rightEyeOuter, F.rightEyeInner, F.rightLidUpper, F.rightLidLower),
    cornerLeft: dot(sub(p(F.mouthLeft), nose), across) / span,
    cornerRight: -dot(sub(p(F.mouthRight), nose), across) / span,
    browLeft: browHeight(F.leftBrowInner, F.leftEyeInner),
    browRight: browHeight(F.rightBrowInner, F.rightEyeInner),
  };
  return Object.values(m).every(Number.isFinite) ? m : null;
}

// The ARKit-named blendshape values (0..1) of one set of measures against a neutral one.
export function blendshapesOf(m, neutral) {
  const rel = (now, base) => (now - base) / base;
  const brow = (m.browLeft + m.browRight) / 2 - (neutral.browLeft + neutral.browRight) / 2;
  return {
    jawOpen: ramp(m.mouthGap - neutral.mouthGap, FACE_RANGES.jawOpen),
    eyeBlinkLeft: ramp(-rel(m.eyeLeft, neutral.eyeLeft), FACE_RANGES.eyeBlink),
    eyeBlinkRight: ramp(-rel(m.eyeRight, neutral.eyeRight), FACE_RANGES.eyeBlink),
    mouthSmileLeft: ramp(rel(m.cornerLeft, neutral.cornerLeft), FACE_RANGES.mouthSmile),
    mouthSmileRight: ramp(rel(m.cornerRight, neutral.cornerRight), FACE_RANGES.mouthSmile),
    browInnerUp: ramp(brow, FACE_RANGES.browInnerUp),
    browDownLeft: ramp(neutral.browLeft - m.browLeft, FACE_RANGES.browDown),
    browDownRight: ramp(neutral.browRight - m.browRight, FACE_RANGES.browDown),
  };
}

// Blendshape values → the 10 expression parameters, as mocap::VmcReceiver applies its table: each
// name (case-insensitive) drives its targets with their weights, summed, clamped to ±10; a name
// without an entry is ignored.
const lowered = new WeakMap();  // map → its names lower-cased, built once per map, not per frame
function tableOf(map) {
  if (!lowered.has(map)) lowered.set(map, new Map(Object.entries(map.map).map(([k, v]) => [k.toLowerCase(), v])));
  return lowered.get(map);
}

export function expressionOf(values, map = DEFAULT_EXPRESSION_MAP) {
  const e = new Array(10).fill(0);
  const table = tableOf(map);
  for (const [name, value] of Object.entries(values)) {
    if (!Number.isFinite(value)) continue;
    for (const [index, weight] of Object.entries(table.get(name.toLowerCase()) ?? {})) e[Number(index)] += weight * value;
  }
  return e.map((v) => Math.fround(Math.max(-10, Math.min(10, v))));
}

// Per-frame face → expression. The neutral face is the mean of the first faces seen, then follows the frames
// that look neutral (all blendshapes under NEUTRAL_GATE) with an 8 s time constant, the others with a 20 s one, and a mouth
// that closes further than it within half a second: a person who starts out talking reads right
// as soon as their mouth closes; one who starts out smiling reads neutral at first and right
// again within seconds of relaxing; an expression held much longer than that fades. Each blendshape has a One Euro filter (blinks are
// quick: a 3 Hz floor and a high β keep them; a still face gives still values); a lost face eases
// to neutral with the body's 1 s time constant.
const blendshapeFilter = () => new OneEuroFilter(3.0, 1.5, 1.0);

export class FaceSolver {
  constructor({ map = DEFAULT_EXPRESSION_MAP, restTimeConstant = 1.0 } = {}) {
    this.map = map;
    this.restTimeConstant = restTimeConstant;
    this.filters = Object.fromEntries(BLENDSHAPE_NAMES.map((n) => [n, blendshapeFilter()]));
    this.values = Object.fromEntries(BLENDSHAPE_NAMES.map((n) => [n, 0]));
    this.neutral = null;
    this.faces = 0;  // faces seen, up to NEUTRAL_FIRST_FACES
    this.found = false;
  }

  // landmarks: one face's 468 points or null; dt: seconds since the previous call. Returns the
  // 10 expression parameters.
  solve(landmarks, dt) {
    const m = faceMeasures(landmarks);
    this.found = m !== null;
    if (m) {
      if (this.faces < NEUTRAL_FIRST_FACES) {  // the running mean of the first faces
        this.faces += 1;
        if (!this.neutral) this.neutral = { ...m };
        else for (const key of Object.keys(m)) this.neutral[key] += (m[key] - this.neutral[key]) / this.faces;
      }
      const raw = blendshapesOf(m, this.neutral);
      if (dt > 0) {
        const looksNeutral = BLENDSHAPE_NAMES.every((n) => raw[n] < NEUTRAL_GATE);
        const k = 1 - Math.exp(-dt / (looksNeutral ? NEUTRAL_TIME_CONSTANT_S : HELD_TIME_CONSTANT_S));
        for (const key of Object.keys(m)) this.neutral[key] += k * (m[key] - this.neutral[key]);
        if (m.mouthGap < this.neutral.mouthGap) this.neutral.mouthGap += (1 - Math.exp(-dt / CLOSING_TIME_CONSTANT_S)) * (m.mouthGap - this.neutral.mouthGap);
      }
      for (const n of BLENDSHAPE_NAMES) this.values[n] = Math.min(1, Math.max(0, this.filters[n].filter(raw[n], dt)));
    } else {
      const keep = this.restTimeConstant > 0 && dt > 0 ? Math.exp(-dt / this.restTimeConstant) : 0;
      for (const n of BLENDSHAPE_NAMES) {
        this.values[n] *= keep;
        this.filters[n] = blendshapeFilter();
      }
    }
    return expressionOf(this.values, this.map);
  }
}

// The square crop (in video pixels) that holds the head, from the body tracker's image
// landmarks (nose, eyes, ears: 0..8). Face Mesh's detector is made for faces near the camera; a
// person standing back is a small face in a large picture. Without them (a face close to the
// camera, the body out of the picture) the largest centred square.
export function headCrop(image, width, height) {
  const whole = () => { const size = Math.min(width, height); return { x: Math.round((width - size) / 2), y: Math.round((height - size) / 2), size }; };
  if (!image) return whole();
  const seen = [0, 1, 2, 3, 4, 5, 6, 7, 8].map((i) => image[i]).filter((l) => l && Number.isFinite(l.x) && Number.isFinite(l.y) && (l.visibility ?? 1) >= 0.5);
  if (seen.length < 4) return whole();
  const xs = seen.map((l) => l.x * width), ys = seen.map((l) => l.y * height);
  const cx = (Math.min(...xs) + Math.max(...xs)) / 2, cy = (Math.min(...ys) + Math.max(...ys)) / 2;
  const spread = Math.max(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys));
  const size = Math.min(Math.max(width, height), Math.max(48, spread * 2.6));
  return { x: Math.round(cx - size / 2), y: Math.round(cy - size / 2 + size * 0.05), size: Math.round(size) };
}
