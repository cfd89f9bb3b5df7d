// The browser client's pure modules under Node, checked against the C++ core: pose packing, the
// BVH retarget (against `splatcast convert`), model-file refusals, SHA-256, the jitter buffer, the
// fixed-point pose coding (against `splatcast pose-coding`).
import assert from 'node:assert/strict';
import crypto from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';
import { parseBvh, retargetBvh, BvhError } from '../../client-web/src/bvh.js';
import { DEFAULT_EXPRESSION_MAP } from '../../client-web/src/expression_map.js';
import { BLENDSHAPE_NAMES, F, FaceSolver, blendshapesOf, expressionOf, faceMeasures, headCrop } from '../../client-web/src/face.js';
import { JitterBuffer } from '../../client-web/src/jitter.js';
import { LandmarkSolver, POSE_LANDMARKS } from '../../client-web/src/landmarks.js';
import { ModelError, parseModel } from '../../client-web/src/model.js';
import { expandPackedModel, expandPackedPrefix, isPackedModel, packedLayout } from '../../client-web/src/model_pack.js';
import { motionPose } from '../../client-web/src/motion.js';
import { decodePose, encodePose, floatToHalf, halfToFloat, interpolatePose, rodrigues } from '../../client-web/src/pose.js';
import { KEY_FRAME_BYTES, PoseStreamDecoder } from '../../client-web/src/pose_coding.js';
import { sha256Hex } from '../../client-web/src/sha256.js';
import { bin, readPoseTrack, run, sharedData, workDir } from './harness.mjs';

const work = workDir('unit');
const modelFile = path.join(work, 'small.sca');
run(bin.splatcast, ['make-demo', '-o', modelFile, '--gaussians', '4000', '--nodes', '400', '--kept', '500']);
const modelBytes = fs.readFileSync(modelFile);
const arrayBuffer = (b) => b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);

test('f16 conversion rounds to nearest even and round-trips every half', () => {
  for (let h = 0; h < 0x10000; h++) {
    const f = halfToFloat(h);
    if (Number.isNaN(f)) continue;
    assert.equal(floatToHalf(f), h, `half 0x${h.toString(16)}`);
  }
  assert.equal(floatToHalf(1 + 2 ** -11), floatToHalf(1));   // a tie goes to even
  assert.equal(floatToHalf(70000), 0x7c00);                 // overflow is +inf
});

test('pose coding: the page decodes what the C++ coder sends, key frames and deltas, through drops', () => {
  const hex = (h) => Uint8Array.from(h.match(/../g).map((b) => parseInt(b, 16)));
  for (const [source, drop] of [['walk', '0.25'], [path.join(sharedData, 'mocapbank_clip.bvh'), '0']]) {
    const lines = run(bin.splatcast, ['pose-coding', source, '--drop', drop, '--frames', '300']).trim().split('\n').map((l) => JSON.parse(l));
    assert.ok(lines.length > 100, `${lines.length} frames`);
    const d = new PoseStreamDecoder();
    let deltas = 0;
    for (const l of lines) {
      const coded = hex(l.coded);
      if (coded[0] === 2) deltas++;
      else assert.equal(coded.length, KEY_FRAME_BYTES);
      const pose = d.decode({ sequence: BigInt(l.sequence), captureTimeUs: BigInt(l.capture_time_us), coded, pose: new Uint8Array() });
      assert.ok(pose, `frame ${l.sequence} decoded`);
      for (let i = 0; i < 79; i++) assert.ok(Math.abs(pose[i] - l.pose[i]) <= 1e-6 * Math.max(1, Math.abs(l.pose[i])), `frame ${l.sequence} [${i}]`);
      if (coded[0] === 2) assert.equal(l.capture_time_us, 0);
      assert.ok(d.captureTimeUs >= 1800000000000000n);
    }
    assert.ok(deltas > lines.length / 2, `${deltas} deltas of ${lines.length}`);
  }
  // A delta out of its chain waits for a key frame; damage is refused by name, the state kept.
  const lines = run(bin.splatcast, ['pose-coding', 'wave', '--frames', '3']).trim().split('\n').map((l) => JSON.parse(l));
  const frame = (l) => ({ sequence: BigInt(l.sequence), captureTimeUs: BigInt(l.capture_time_us), coded: hex(l.coded), pose: new Uint8Array() });
  const d = new PoseStreamDecoder();
  assert.equal(d.decode(frame(lines[1])), null);
  assert.ok(d.decode(frame(lines[0])));
  assert.throws(() => d.decode({ ...frame(lines[1]), coded: hex(lines[1].coded).subarray(0, 5) }), /truncated/);
  assert.throws(() => d.decode({ ...frame(lines[0]), coded: hex(lines[0].coded).subarray(1) }), /frame.coded/);
  assert.equal(d.sequence, 1n);
  assert.ok(d.decode(frame(lines[1])) && d.decode(frame(lines[2])));
});

test('packed models: the page expands them to the very tensors the C++ reader makes, and refuses damage by name', async () => {
  const packedFile = path.join(work, 'small.scp'), unpackedFile = path.join(work, 'small-unpacked.sca');
  run(bin.splatcast, ['pack', modelFile, packedFile]);
  run(bin.splatcast, ['pack', '--unpack', packedFile, unpackedFile]);
  const packed = fs.readFileSync(packedFile);
  assert.ok(packed.length < modelBytes.length / 2, `${packed.length} of ${modelBytes.length} bytes`);
  assert.ok(isPackedModel(arrayBuffer(packed)));
  assert.ok(!isPackedModel(arrayBuffer(modelBytes)));
  const js = parseModel(await expandPackedModel(arrayBuffer(packed)));
  const cpp = parseModel(arrayBuffer(fs.readFileSync(unpackedFile)));
  for (const [name, t] of Object.entries(cpp.tensors)) {
    const a = new Uint8Array(t.view.buffer, t.view.byteOffset, t.byteLength);
    const b = js.tensors[name];
    assert.deepEqual(Buffer.from(b.view.buffer, b.view.byteOffset, b.byteLength), Buffer.from(a), `tensor ${name}`);
  }
  // Every prefix that holds the head: the page's preview is the C++ preview, tensor for tensor.
  const layout = packedLayout(packed);
  assert.equal(layout.fileBytes, packed.length);
  assert.equal(layout.parts.length, 5);
  for (let p = 0; p < layout.parts.length; p++) {
    const end = p + 1 < layout.parts.length ? layout.parts[p + 1].end - 1 : packed.length;
    const previewFile = path.join(work, `small-preview-${p}.sca`);
    run(bin.splatcast, ['pack', '--unpack', '--prefix', String(end), packedFile, previewFile]);
    const cppPreview = parseModel(arrayBuffer(fs.readFileSync(previewFile)));
    const preview = await expandPackedPrefix(Uint8Array.from(packed.subarray(0, end)));
    assert.equal(preview.levelsPresent, p, `prefix of ${end} bytes`);
    assert.equal(preview.complete, p === 4);
    const jsPreview = parseModel(preview.buffer);
    for (const [name, t] of Object.entries(cppPreview.tensors)) {
      const b = jsPreview.tensors[name];
      assert.equal(b.offset, t.offset, `tensor ${name}: the preview keeps the complete layout`);
      assert.deepEqual(Buffer.from(b.view.buffer, b.view.byteOffset, b.byteLength), Buffer.from(t.view.buffer, t.view.byteOffset, t.byteLength),
        `tensor ${name} of the preview from ${end} bytes`);
    }
  }
  await assert.rejects(expandPackedPrefix(Uint8Array.from(packed.subarray(0, layout.parts[0].end - 1))), /prefix/);
  const damaged = (edit) => {
    const copy = Uint8Array.from(packed);
    edit(copy, new DataView(copy.buffer));
    return expandPackedModel(copy.buffer);
  };
  await assert.rejects(damaged((b) => b.fill(0, 0, 1)), /magic/);
  await assert.rejects(damaged((b, dv) => dv.setUint32(8, 1, true)), /retired/);
  await assert.rejects(damaged((b, dv) => dv.setUint32(8, 3, true)), /version/);
  await assert.rejects(damaged((b, dv) => dv.setUint32(16, dv.getUint32(16, true) + 4, true)), /data_length/);
  await assert.rejects(damaged((b, dv) => dv.setUint32(20, 1, true)), /data_length/);
  await assert.rejects(damaged((b, dv) => dv.setUint32(28, 1, true)), /parts/);
  await assert.rejects(damaged((b, dv) => dv.setUint32(32 + 16 * 2 + 8, dv.getUint32(32 + 16 * 2 + 8, true) + 4, true)), /parts\[/);
  await assert.rejects(damaged((b) => b.fill(0x55, b.length - 64)), /deflate|inflate/);
  await assert.rejects(expandPackedModel(arrayBuffer(packed.subarray(0, 20))), /truncated/);
  await assert.rejects(expandPackedModel(arrayBuffer(packed.subarray(0, packed.length - 1))), /parts end/);
});

test('pose packing: 164 bytes, root as f32, refusals', () => {
  const pose = motionPose('wave', 0.3);
  pose[0] = 1.234567;
  const bytes = encodePose(pose);
  assert.equal(bytes.length, 164);
  const back = decodePose(bytes);
  assert.equal(back[0], Math.fround(1.234567));
  for (let i = 3; i < 79; i++) assert.ok(Math.abs(back[i] - pose[i]) <= Math.abs(pose[i]) * 1e-3 + 1e-4, `value ${i}`);
  assert.throws(() => decodePose(bytes.subarray(1)), /164/);
  const nan = new Uint8Array(bytes);
  new DataView(nan.buffer).setFloat32(0, NaN, true);
  assert.throws(() => decodePose(nan), /finite/);
});

test('interpolation: endpoints exact, slerp halfway between two rotations', () => {
  const a = new Float64Array(79), b = new Float64Array(79);
  b[3 + 3 * 16 + 2] = 1.0;   // left shoulder (joint 16) about z by 1 rad
  b[0] = 2;
  const mid = interpolatePose(a, b, 0.5);
  assert.ok(Math.abs(mid[3 + 3 * 16 + 2] - 0.5) < 1e-12);
  assert.ok(Math.abs(mid[0] - 1) < 1e-12);
  assert.deepEqual([...interpolatePose(a, b, 1)].map((v) => +v.toFixed(9)), [...b].map((v) => +v.toFixed(9)));
});

// Rotation-matrix distance, so axis-angle sign flips near π do not count as differences.
function maxRotationError(p, q) {
  let worst = 0;
  for (let j = 0; j < 22; j++) {
    const o = 3 + 3 * j;
    const a = rodrigues(p[o], p[o + 1], p[o + 2]), b = rodrigues(q[o], q[o + 1], q[o + 2]);
    for (let k = 0; k < 9; k++) worst = Math.max(worst, Math.abs(a[k] - b[k]));
  }
  return worst;
}

for (const file of ['walk_120fps.bvh', 'mixamo_rig.bvh', 'mocapbank_clip.bvh']) {
  test(`BVH retarget matches the C++ core: ${file}`, () => {
    const src = path.join(sharedData, file);
    const spt = path.join(work, `${file}.spt`);
    run(bin.splatcast, ['convert', src, spt]);
    const cpp = readPoseTrack(spt, halfToFloat);
    const model = parseModel(arrayBuffer(modelBytes));
    const js = retargetBvh(parseBvh(fs.readFileSync(src, 'utf8')), model.tensors.joint_rest.view);
    assert.equal(js.frames.length, cpp.frames.length);
    assert.ok(Math.abs(js.fps - cpp.fps) < 1e-3);
    let rot = 0, root = 0;
    for (let f = 0; f < js.frames.length; f += 7) {
      rot = Math.max(rot, maxRotationError(js.frames[f], cpp.frames[f]));
      for (let i = 0; i < 3; i++) root = Math.max(root, Math.abs(js.frames[f][i] - cpp.frames[f][i]));
    }
    // The C++ track stores rotations as f16 (about 1e-3 relative): the JS values agree within that.
    assert.ok(rot < 4e-3, `rotation matrices differ by ${rot}`);
    assert.ok(root < 1e-5, `root translation differs by ${root} m`);
  });
}

// Rigs unlike ours, built by the C++ test support from a known SMPL-X motion (tests/core/bvh_rigs.h):
// the browser's retarget must give the motion back within 2° per joint and 1 cm of root path.
test('BVH retarget: rigs unlike ours give back the known motion', () => {
  const dir = path.join(work, 'rigs');
  const labels = run(process.env.SPLATCAST_MAKE_BVH_RIGS, [dir]).trim().split('\n');
  assert.ok(labels.length >= 6, labels.join(', '));
  const model = parseModel(arrayBuffer(modelBytes));
  for (const label of labels) {
    const expected = readPoseTrack(path.join(dir, `${label}.spt`), halfToFloat);
    const js = retargetBvh(parseBvh(fs.readFileSync(path.join(dir, `${label}.bvh`), 'utf8')), model.tensors.joint_rest.view);
    assert.equal(js.frames.length, expected.frames.length, label);
    let worst = 0, root = 0;
    for (let f = 0; f < js.frames.length; f++) {
      for (let j = 0; j < 22; j++) {
        const o = 3 + 3 * j;
        const a = rodrigues(js.frames[f][o], js.frames[f][o + 1], js.frames[f][o + 2]);
        const b = rodrigues(expected.frames[f][o], expected.frames[f][o + 1], expected.frames[f][o + 2]);
        // The angle of aᵀb.
        let trace = 0;
        for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) trace += a[3 * c + r] * b[3 * c + r];
        worst = Math.max(worst, Math.acos(Math.max(-1, Math.min(1, (trace - 1) / 2))) * 180 / Math.PI);
      }
      for (let i = 0; i < 3; i++) root = Math.max(root, Math.abs(js.frames[f][i] - expected.frames[f][i]));
    }
    assert.ok(worst < 2, `${label}: a joint is ${worst.toFixed(3)}° off`);
    assert.ok(root < 0.01, `${label}: the root path is ${root} m off`);
    const tPose = label.includes('T-pose') && !label.includes('tilted');
    assert.equal(js.report.warnings.some((w) => w.includes('not a T-pose')), !tPose, `${label}: ${js.report.warnings.join('; ')}`);
    assert.equal(js.report.abovePelvis.length, label.includes('trajectory') ? 1 : 0, label);
    assert.equal(js.report.upAxis, label.includes('Z-up') ? '+Z' : '+Y', label);
  }
});

test('BVH refusals name the problem', () => {
  assert.throws(() => parseBvh('HIERARCHY\nROOT Hips\n{\nOFFSET 0 0\n'), BvhError);
  assert.throws(() => parseBvh('nonsense'), /expected 'HIERARCHY'/);
  const ok = fs.readFileSync(path.join(sharedData, 'mocapbank_clip.bvh'), 'utf8');
  assert.throws(() => parseBvh(ok.slice(0, ok.length - 2000)), /truncated|more values|finite/);
  assert.throws(() => parseBvh(ok.replace(/Frame Time:\s*\S+/, 'Frame Time: -1')), /Frame Time/);
  const unnamed = ok.replace(/JOINT \S+/, 'JOINT lol');
  assert.doesNotThrow(() => parseBvh(unnamed));
});

test('model file: parses the demo and refuses damage by name', () => {
  const m = parseModel(arrayBuffer(modelBytes));
  assert.equal(m.counts.N, 4000);
  assert.equal(m.tensors.position.view.length, 12000);
  const damaged = (edit) => {
    const b = Buffer.from(modelBytes);
    edit(b);
    return arrayBuffer(b);
  };
  assert.throws(() => parseModel(arrayBuffer(modelBytes.subarray(0, 10))), /truncated/);
  assert.throws(() => parseModel(damaged((b) => b.write('XPLATCAV', 0))), /magic/);
  assert.throws(() => parseModel(damaged((b) => b.writeUInt32LE(2, 8))), /version/);
  assert.throws(() => parseModel(damaged((b) => b.writeUInt32LE(5 << 20, 12))), /manifest_length/);
  assert.throws(() => parseModel(arrayBuffer(modelBytes.subarray(0, modelBytes.length - 300))), ModelError);
  // An out-of-range component index in the tensor data.
  const comp = m.tensors.component;
  assert.throws(() => parseModel(damaged((b) => b.writeUInt16LE(65535, comp.offset))), /component/);
});

test('SHA-256 fallback equals node:crypto', () => {
  for (const n of [0, 55, 56, 64, 1000, 123457]) {
    const b = crypto.randomBytes(n);
    assert.equal(sha256Hex(new Uint8Array(b)), crypto.createHash('sha256').update(b).digest('hex'));
  }
  assert.equal(sha256Hex(new Uint8Array(modelBytes)), crypto.createHash('sha256').update(modelBytes).digest('hex'));
});

test('jitter buffer: plays out behind real time, interpolates, drops late frames', () => {
  const jb = new JitterBuffer(50);
  const pose = (x) => { const p = new Float64Array(79); p[0] = x; return p; };
  // Frames every 33 ms, transit 10 ms; one arrives late and out of order.
  for (let i = 0; i < 10; i++) jb.push(BigInt(i + 1), i * 33000, pose(i), i * 33000 + 10000);
  jb.push(3n, 2 * 33000, pose(99), 400000);
  assert.equal(jb.late, 1);
  // At local time 9·33 ms + 10 ms the playout point is 50 ms earlier on the capture clock.
  const now = 9 * 33000 + 10000;
  const p = jb.sample(now);
  const expected = (9 * 33000 - 50000) / 33000;
  assert.ok(Math.abs(p[0] - expected) < 1e-9, `${p[0]} vs ${expected}`);
  // A gap in the sequence is counted; with nothing newer the last pose is held.
  jb.push(13n, 12 * 33000, pose(12), 12 * 33000 + 10000);
  assert.equal(jb.gaps, 2);
  assert.equal(jb.sample(10e6)[0], 12);
});

// The browser's landmark solver is the C++ one's twin: the same sequence (a walk and a wave with
// landmark noise, hidden, missing and far-off landmarks, the person gone for a while), through the
// filter, gives the same parameters frame by frame (tests/tools/make_landmark_fixtures.cpp).
test('landmark solver: the browser twin gives what the C++ solver gives on the shared fixtures', () => {
  const file = path.join(work, 'landmarks.json');
  run(process.env.SPLATCAST_MAKE_LANDMARK_FIXTURES, [file]);
  const fixtures = JSON.parse(fs.readFileSync(file, 'utf8'));
  const solver = new LandmarkSolver(fixtures.rest);
  let worst = 0, worstFrame = -1;
  for (const [f, frame] of fixtures.frames.entries()) {
    assert.equal(frame.landmarks.length, POSE_LANDMARKS);
    const marks = frame.landmarks.map(([x, y, z, visibility]) => ({ x: x ?? NaN, y: y ?? NaN, z: z ?? NaN, visibility }));
    const pose = solver.solve(marks, frame.dt);
    for (let i = 0; i < 79; i++) {
      assert.ok(Number.isFinite(pose[i]), `frame ${f}: value ${i} is not finite`);
      const e = Math.abs(pose[i] - frame.pose[i]);
      if (e > worst) { worst = e; worstFrame = f; }
    }
  }
  assert.ok(worst < 1e-4, `the twins differ by ${worst} (frame ${worstFrame})`);
  assert.ok(fixtures.frames.length >= 180);
});

test('expressions: the page\'s face table is the VMC input\'s (splatcast-publish --print-expression-map)', () => {
  const printed = JSON.parse(run(path.join(path.dirname(bin.splatcast), 'splatcast-publish'), ['--print-expression-map']));
  const norm = (m) => Object.fromEntries(Object.entries(m.map).map(([k, v]) => [k.toLowerCase(),
    Object.fromEntries(Object.entries(v).map(([i, w]) => [i, Math.fround(w)]))]));
  assert.equal(printed.version, DEFAULT_EXPRESSION_MAP.version);
  assert.deepEqual(norm(DEFAULT_EXPRESSION_MAP), norm(printed));
  // Applied as the C++ receiver applies it: summed, clamped to ±10, unknown names ignored.
  const e = expressionOf({ jawOpen: 1, eyeBlinkLeft: 1, eyeBlinkRight: 0.5, mouthSmileLeft: 0.5, mouthSmileRight: 0.5, notAShape: 1, browInnerUp: NaN });
  assert.deepEqual([...e], [2, 1, 0, 0, 0, Math.fround(1.125), 0, 0, 0, 0]);
  assert.equal(expressionOf({ jawOpen: 100 })[0], 10);
});

// Face Mesh's landmarks of a real run (the trained demo avatar's neutral face), then moved as a
// face moves: the measures read the change, each blendshape on its own.
test('face: neutral reads neutral, each expression reads as itself, bad landmarks are refused', () => {
  const neutral = JSON.parse(fs.readFileSync(path.join(import.meta.dirname, 'face_neutral.json'), 'utf8')).landmarks.map(([x, y, z]) => ({ x, y, z }));
  assert.equal(neutral.length, 468);
  const base = faceMeasures(neutral);
  assert.ok(base, 'the recorded face measures');
  const span = Math.hypot(neutral[F.leftEyeOuter].x - neutral[F.rightEyeOuter].x, neutral[F.leftEyeOuter].y - neutral[F.rightEyeOuter].y);
  const moved = (moves) => {
    const lm = neutral.map((p) => ({ ...p }));
    for (const [ids, dx, dy] of moves) for (const i of [ids].flat()) { lm[i].x += dx * span; lm[i].y += dy * span; }
    return blendshapesOf(faceMeasures(lm), base);
  };
  const still = blendshapesOf(base, base);
  for (const n of BLENDSHAPE_NAMES) assert.equal(still[n], 0, n);
  const only = (values, name, atLeast) => {
    for (const n of BLENDSHAPE_NAMES) {
      if (n === name || (Array.isArray(name) && name.includes(n))) assert.ok(values[n] >= atLeast, `${n} ${values[n]}`);
      else assert.ok(values[n] < 0.1, `${n} ${values[n]} moved with ${name}`);
    }
  };
  only(moved([[F.lipLowerInner, 0, 0.3]]), 'jawOpen', 0.8);                                          // image y grows downwards
  // Closing: each upper lid point 85% of its way down to the lower one.
  only(moved(F.rightLidUpper.map((u, k) => [u, 0.85 * (neutral[F.rightLidLower[k]].x - neutral[u].x) / span,
    0.85 * (neutral[F.rightLidLower[k]].y - neutral[u].y) / span])), 'eyeBlinkRight', 0.9);
  only(moved([[F.mouthLeft, 0.05, -0.02], [F.mouthRight, -0.05, -0.02]]), ['mouthSmileLeft', 'mouthSmileRight'], 0.8);
  only(moved([[[F.leftBrowInner, F.rightBrowInner], 0, -0.08]]), 'browInnerUp', 0.9);
  only(moved([[[F.leftBrowInner, F.rightBrowInner], 0, 0.05]]), ['browDownLeft', 'browDownRight'], 0.9);
  // The same face four times larger and shifted reads the same.
  const big = blendshapesOf(faceMeasures(neutral.map((p) => ({ x: 4 * p.x + 7, y: 4 * p.y - 3, z: 4 * p.z }))), base);
  for (const n of BLENDSHAPE_NAMES) assert.ok(big[n] < 1e-6, `${n} ${big[n]} at another scale`);
  // Missing, short, NaN and collapsed faces are refused.
  assert.equal(faceMeasures(null), null);
  assert.equal(faceMeasures(neutral.slice(0, 400)), null);
  const hole = neutral.map((p) => ({ ...p })); hole[F.lipUpperInner] = { x: NaN, y: 0, z: 0 };
  assert.equal(faceMeasures(hole), null);
  assert.equal(faceMeasures(neutral.map(() => ({ x: 0.5, y: 0.5, z: 0 }))), null);
});

test('face solver: still face still, learns the neutral face, eases to neutral when the face is lost', () => {
  const neutral = JSON.parse(fs.readFileSync(path.join(import.meta.dirname, 'face_neutral.json'), 'utf8')).landmarks.map(([x, y, z]) => ({ x, y, z }));
  const span = Math.hypot(neutral[F.leftEyeOuter].x - neutral[F.rightEyeOuter].x, neutral[F.leftEyeOuter].y - neutral[F.rightEyeOuter].y);
  const open = neutral.map((p, i) => (i === F.lipLowerInner ? { ...p, y: p.y + 0.3 * span } : p));
  const solver = new FaceSolver();
  let e;
  for (let i = 0; i < 30; i++) e = solver.solve(neutral, 1 / 30);
  assert.ok(e.every((v) => v === 0), `a still neutral face: ${e}`);
  for (let i = 0; i < 15; i++) e = solver.solve(open, 1 / 30);
  assert.ok(e[0] > 1.5, `mouth open half a second: e0 ${e[0]}`);
  // Lost: eases back (1 s time constant), never jumps.
  let last = e[0];
  for (let i = 0; i < 90; i++) {
    e = solver.solve(null, 1 / 30);
    assert.ok(e[0] <= last + 1e-9 && last - e[0] < 0.2, `eased ${last} -> ${e[0]}`);
    last = e[0];
  }
  assert.ok(e[0] < 0.2 && !solver.found);
  // Someone who starts with the mouth open reads neutral at first, then right within two seconds of closing it.
  const late = new FaceSolver();
  for (let i = 0; i < 10; i++) late.solve(open, 1 / 30);
  for (let i = 0; i < 60; i++) e = late.solve(neutral, 1 / 30);
  for (let i = 0; i < 15; i++) e = late.solve(open, 1 / 30);
  assert.ok(e[0] > 1.0, `after relearning the neutral face, an open mouth reads open: e0 ${e[0]}`);
  // An expression held for good fades (20 s time constant): open for 40 s more, it reads nearly neutral.
  for (let i = 0; i < 1200; i++) e = late.solve(open, 1 / 30);
  assert.ok(e[0] < 0.5, `a mouth held open 40 s still reads open: e0 ${e[0]}`);
  // A head crop from the body's head landmarks; the whole centred square without them.
  assert.deepEqual(headCrop(null, 640, 480), { x: 80, y: 0, size: 480 });
  const image = Array.from({ length: 33 }, () => ({ x: 0.5, y: 0.2, visibility: 0.9 }));
  image[7] = { x: 0.45, y: 0.2, visibility: 0.9 }; image[8] = { x: 0.55, y: 0.2, visibility: 0.9 };
  const crop = headCrop(image, 640, 480);
  assert.ok(crop.size >= 64 && crop.size < 240 && Math.abs(crop.x + crop.size / 2 - 320) < 2, JSON.stringify(crop));
});
