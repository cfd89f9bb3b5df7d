#!/usr/bin/env node
// Camera presence over whole clips (issue 23): how well the page's camera tracking follows a person
// who moves. For each procedural motion (walk, wave, squat) and view (front; three-quarter: the
// camera 45° round), the trained demo avatar performing it is rendered by `splatcast render
// --frames` (the ground truth is the very track it renders), every frame stamped with its index in
// a 12-block bar code along the bottom edge, and played at 10 fps by Chromium's fake camera to a
// page with ?publish=camera. A viewer in the same room receives the stream; each received pose is
// matched, by its capture time, to the frame the tracker copied from the camera (the bench wraps
// the page's drawImage to read the bar code off that copy: the page itself knows nothing of it),
// and compared with that frame's true pose.
//
// Per joint: the angle between the tracked and the true direction of the bone it turns, in the
// pelvis's frame (shoulder → upper arm, elbow → forearm, hip → thigh, knee → shin), so a heading
// error is not counted again in every limb; the heading (the pelvis's forward over the floor) on
// its own. Targets (issue 23): median ≤ 15° per joint, ≤ 10° heading, fewer than 5% of frames with
// any of the eight joints off by more than 45°.
//
//   node bench/bench_camera_motion.mjs [--seconds 24] [--tracker lite|full|auto (default lite)] [--motions walk,wave,squat] [--views front,three-quarter]
import fs from 'node:fs';
import path from 'node:path';
import { PNG } from 'pngjs';
import { chromium } from 'playwright-core';
import { axisAngle } from '../client-web/src/bvh.js';
import { parseModel } from '../client-web/src/model.js';
import { forwardKinematics, halfToFloat, rodrigues } from '../client-web/src/pose.js';
import { bin, chromiumArgs, chromiumPath, openPage, pngToY4m, readPoseTrack, root, run, startServer, waitFor, workDir } from '../tests/web/harness.mjs';

const argv = process.argv.slice(2);
const opt = (name, fallback) => { const i = argv.indexOf(name); return i >= 0 && argv[i + 1] ? argv[i + 1] : fallback; };
const seconds = Number(opt('--seconds', 24)) || 24;
const trackerModel = opt('--tracker', 'lite');
const motions = opt('--motions', 'walk,wave,squat').split(',');
const views = opt('--views', 'front,three-quarter').split(',').map((v) => ({ name: v, azimuth: v === 'front' ? 0 : 45 }));
const CLIP = 120, FPS = 10, STEP = 3;   // 12 s at 10 fps: every 3rd frame of the 30 fps motion, 3 loops of its 4 s
const WIDTH = 360, HEIGHT = 480, BITS = 10, BLOCKS = 12, STRIP = 8;

const work = workDir('bench-camera-motion');
const avatars = path.join(work, 'avatars');
fs.mkdirSync(avatars);
const model = path.join(root, 'assets/demo-avatar.sca');
fs.copyFileSync(model, path.join(avatars, 'demo.sca'));
const buf = fs.readFileSync(model);
const jointRest = parseModel(buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength)).tensors.joint_rest.view;
const PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19];
const JOINTS = { left_shoulder: [16, 18], right_shoulder: [17, 19], left_elbow: [18, 20], right_elbow: [19, 21],
  left_hip: [1, 4], right_hip: [2, 5], left_knee: [4, 7], right_knee: [5, 8] };

// The bar code: block 0 black and block 11 white (the guards), blocks 1..10 the index's bits (black = 1).
function stamp(file, index) {
  const png = PNG.sync.read(fs.readFileSync(file));
  const bw = Math.floor(png.width / BLOCKS);
  for (let y = png.height - STRIP; y < png.height; y++) {
    for (let x = 0; x < png.width; x++) {
      const b = Math.min(BLOCKS - 1, Math.floor(x / bw));
      const black = b === 0 || (b >= 1 && b <= BITS && ((index >> (b - 1)) & 1));
      const i = 4 * (y * png.width + x);
      png.data[i] = png.data[i + 1] = png.data[i + 2] = black ? 0 : 255;
      png.data[i + 3] = 255;
    }
  }
  fs.writeFileSync(file, PNG.sync.write(png));
}

// Runs in the camera page before its scripts: after each drawImage of the camera's video into a
// canvas of its size (the tracker's copy of the frame), read the bar code off the copy.
function tagReader({ BITS, BLOCKS, STRIP }) {
  const draw = CanvasRenderingContext2D.prototype.drawImage;
  window.__tags = [];
  CanvasRenderingContext2D.prototype.drawImage = function (source, ...rest) {
    const us = (performance.timeOrigin + performance.now()) * 1000;
    const result = draw.call(this, source, ...rest);
    if (source instanceof HTMLVideoElement && this.canvas.width === source.videoWidth && this.canvas.height === source.videoHeight) {
      window.__frameCanvas = this.canvas;
      const w = this.canvas.width, bw = Math.floor(w / BLOCKS);
      const row = this.getImageData(0, this.canvas.height - STRIP / 2, w, 1).data;
      const dark = (b) => { let s = 0; for (let x = b * bw + 4; x < (b + 1) * bw - 4; x++) s += row[4 * x]; return s / (bw - 8) < 128; };
      let index = 0;
      for (let b = 1; b <= BITS; b++) if (dark(b)) index |= 1 << (b - 1);
      window.__tags.push({ us, index, valid: dark(0) && !dark(BLOCKS - 1) });
    }
    return result;
  };
}

const yaw = (deg) => rodrigues(0, deg * Math.PI / 180, 0);
const mul3 = (a, b) => { const o = new Array(9); for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) o[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c]; return o; };
// The pose as the camera at `azimuth` sees it: the whole body turned by -azimuth about +Y.
function seenFrom(pose, azimuth) {
  const p = [...pose];
  const w = axisAngle(mul3(yaw(-azimuth), rodrigues(p[3], p[4], p[5])));
  p[3] = w[0]; p[4] = w[1]; p[5] = w[2];
  return p;
}
function heading(p) {
  const m = rodrigues(p[3], p[4], p[5]);
  return Math.atan2(m[2], m[8]) * 180 / Math.PI;   // the pelvis's +Z, over the floor
}
// Degrees per joint (bone directions in the pelvis's frame) and of the heading.
function errors(tracked, truth) {
  const bodyOnly = (p) => { const q = [...p]; q[0] = q[1] = q[2] = q[3] = q[4] = q[5] = 0; return q; };
  const wa = forwardKinematics(bodyOnly(tracked), PARENTS, jointRest, new Float32Array(22 * 12));
  const wb = forwardKinematics(bodyOnly(truth), PARENTS, jointRest, new Float32Array(22 * 12));
  const dir = (w, [p, c]) => { const d = [0, 1, 2].map((k) => w[c][k] - w[p][k]); const l = Math.hypot(...d); return d.map((x) => x / l); };
  const out = {};
  for (const [name, bone] of Object.entries(JOINTS)) {
    const u = dir(wa, bone), v = dir(wb, bone);
    out[name] = Math.acos(Math.max(-1, Math.min(1, u[0] * v[0] + u[1] * v[1] + u[2] * v[2]))) * 180 / Math.PI;
  }
  let dh = Math.abs(heading(tracked) - heading(truth)) % 360;
  out.heading = dh > 180 ? 360 - dh : dh;
  return out;
}
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); const n = s.length; return n ? (n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2) : NaN; };

// The README's picture: the tracked camera frame with the skeleton the page drew over it, beside
// the avatar it drives as a viewer in the room renders it.
const pictureClip = opt('--picture', 'wave-three-quarter');
async function picture(cam, context, room, file) {
  const left = await cam.evaluate(() => {
    const frame = window.__frameCanvas, overlay = document.getElementById('camera-overlay');
    const c = document.createElement('canvas');
    c.width = frame.width; c.height = frame.height;
    const g = c.getContext('2d');
    g.drawImage(frame, 0, 0);
    g.drawImage(overlay, 0, 0, c.width, c.height);
    return c.toDataURL('image/png');
  });
  const big = await openPage(context, `${server.url}/?room=${room}&width=${WIDTH}&height=${HEIGHT}&identity=picture`);
  await waitFor(big, () => window.splatcast.participants().some((p) => p.identity === 'cam-pub' && p.frames >= 2), null, { timeout: 120000, what: 'the picture viewer' });
  await big.waitForTimeout(3000);
  await big.evaluate(() => { document.getElementById('stats').hidden = true; });   // its dark box would hide the face
  await big.waitForTimeout(1500);
  const right = PNG.sync.read(await big.locator('#canvas').screenshot());
  await big.close();
  const a = PNG.sync.read(Buffer.from(left.split(',')[1], 'base64'));
  const out = new PNG({ width: a.width + right.width, height: Math.max(a.height, right.height) });
  out.data.fill(255);
  PNG.bitblt(a, out, 0, 0, a.width, a.height, 0, 0);
  PNG.bitblt(right, out, 0, 0, right.width, right.height, a.width, 0);
  fs.writeFileSync(file, PNG.sync.write(out));
  console.error(`bench-camera-motion: the picture: ${file}`);
}

const server = await startServer({ avatars, logFile: path.join(work, 'server.log') });
const rows = [];
const all = [];
try {
  for (const motion of motions) {
    const spt = path.join(work, `${motion}.spt`);
    run(bin.splatcast, ['convert', '--motion', motion, spt]);
    const track = readPoseTrack(spt, halfToFloat).frames;
    for (const view of views) {
      const clip = `${motion}-${view.name}`;
      const dir = path.join(work, clip);
      fs.mkdirSync(dir);
      const began = Date.now();
      run(bin.splatcast, ['render', model, '--pose-file', spt, '--frames', String(CLIP), '--step', String(STEP), '--azimuth', String(view.azimuth),
        '--width', String(WIDTH), '--height', String(HEIGHT), '--distance', '3.2', '-o', path.join(dir, 'f.png')]);
      const pngs = Array.from({ length: CLIP }, (_, i) => path.join(dir, `f_${String(i).padStart(3, '0')}.png`));
      pngs.forEach((f, i) => stamp(f, i));
      const y4m = path.join(dir, 'take.y4m');
      pngToY4m(pngs, y4m, 1);
      console.error(`bench-camera-motion: ${clip}: rendered ${CLIP} frames in ${((Date.now() - began) / 1000).toFixed(0)} s`);
      const browser = await chromium.launch({ executablePath: chromiumPath, headless: true,
        args: [...chromiumArgs, '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream', `--use-file-for-fake-video-capture=${y4m}`] });
      try {
        const context = await browser.newContext();
        const room = clip.replace(/[^a-z0-9]/g, '');
        const viewer = await openPage(context, `${server.url}/?room=${room}&width=160&height=120&identity=viewer`);
        const cam = await context.newPage({ viewport: { width: 1000, height: 800 } });
        await cam.addInitScript(tagReader, { BITS, BLOCKS, STRIP });
        // The face is left off: it does not move the body, and on SwiftShader it would halve the samples.
        await cam.goto(`${server.url}/?room=${room}&width=160&height=120&identity=cam&publish=camera&face=0&tracker=${trackerModel}`);
        await waitFor(viewer, () => window.splatcast.participants().some((p) => p.identity === 'cam-pub' && p.frames >= 2), null,
          { timeout: 180000, what: `frames from the camera page (${clip})` });
        const received = new Map();
        const until = Date.now() + seconds * 1000;
        while (Date.now() < until) {
          const p = (await viewer.evaluate(() => window.splatcast.participants())).find((q) => q.identity === 'cam-pub');
          if (p?.lastPose && p.lastCaptureUs) received.set(p.lastCaptureUs, p.lastPose);
          await viewer.waitForTimeout(40);
        }
        const tags = await cam.evaluate(() => window.__tags);
        const tracker = (await cam.evaluate(() => window.splatcast.stats())).tracker;
        const perJoint = Object.fromEntries([...Object.keys(JOINTS), 'heading'].map((k) => [k, []]));
        let matched = 0, over45 = 0, unmatched = 0;
        for (const [us, pose] of received) {
          let best = null;
          for (const t of tags) if (t.valid && (!best || Math.abs(t.us - us) < Math.abs(best.us - us))) best = t;
          if (!best || Math.abs(best.us - us) > 5000 || best.index >= CLIP) { unmatched++; continue; }
          const truth = seenFrom(track[(best.index * STEP) % track.length], view.azimuth);
          const e = errors(pose, truth);
          for (const k of Object.keys(perJoint)) perJoint[k].push(e[k]);
          if (Object.keys(JOINTS).some((k) => e[k] > 45)) over45++;
          all.push({ clip, index: best.index, ...e, tracked: [...pose].map((v) => +v.toFixed(4)), truth: truth.map((v) => +v.toFixed(4)) });
          matched++;
        }
        const row = { clip, frames: matched, unmatched, over45: matched ? over45 / matched : NaN, model: tracker?.model, ms: tracker?.ms,
          medians: Object.fromEntries(Object.entries(perJoint).map(([k, v]) => [k, median(v)])) };
        rows.push(row);
        console.error(`bench-camera-motion: ${clip}: ${JSON.stringify(row)}`);
        if (matched) await cam.screenshot({ path: path.join(dir, 'camera-page.png') });
        if (matched && clip === pictureClip) await picture(cam, context, room, path.join(work, 'camera-presence.png'));
      } finally {
        await browser.close();
      }
    }
  }
} finally {
  await server.stop();
}

const f = (x, d = 1) => (Number.isFinite(x) ? x.toFixed(d) : '–');
const pair = (m, side) => `${f(m[`left_${side}`], 0)} / ${f(m[`right_${side}`], 0)}`;
console.log(`\n| clip (${seconds} s, 10 fps camera, SwiftShader) | tracked frames | shoulder L / R ° | elbow L / R ° | hip L / R ° | knee L / R ° | heading ° | frames with a joint > 45° |`);
console.log('|---|---:|---:|---:|---:|---:|---:|---:|');
for (const r of rows) {
  console.log(`| ${r.clip} | ${r.frames} | ${pair(r.medians, 'shoulder')} | ${pair(r.medians, 'elbow')} | ${pair(r.medians, 'hip')} | ${pair(r.medians, 'knee')} | ${f(r.medians.heading)} | ${f(100 * r.over45)}% |`);
}
const overall = Object.fromEntries([...Object.keys(JOINTS), 'heading'].map((k) => [k, median(all.map((e) => e[k]))]));
const bad = all.filter((e) => Object.keys(JOINTS).some((k) => e[k] > 45)).length;
console.log(`| all clips | ${all.length} | ${pair(overall, 'shoulder')} | ${pair(overall, 'elbow')} | ${pair(overall, 'hip')} | ${pair(overall, 'knee')} | ${f(overall.heading)} | ${f(all.length ? 100 * bad / all.length : NaN)}% |`);
console.log(`\nmedians per joint; the tracker model: ${[...new Set(rows.map((r) => r.model))].join(', ')}, ${f(median(rows.map((r) => r.ms)), 0)} ms a frame. Targets: 15° per joint, 10° heading, < 5% of frames over 45°.`);
fs.writeFileSync(path.join(work, 'errors.json'), JSON.stringify({ rows, frames: all }, null, 1));
console.log(`per-frame errors: ${path.join(work, 'errors.json')}; clips and screenshots under ${work}`);
