#!/usr/bin/env node
// Tracks an imported recording (splatcast-train import): every camera's frames through MediaPipe
// Pose — the same vendored model the page's camera presence runs, here in a headless Chromium with
// nothing fetched from anywhere — giving per camera and frame the 33 body landmarks in pixels with
// their visibility, and the person's segmentation mask. `splatcast-train fit` reads them.
//
//   node scripts/track-recording.mjs RECORDING [--model full|lite|heavy] [--cameras a,b] [--frames N]
//
// The heavy model (27 MB) is not copied where the server serves the page (the page runs lite or
// full); this script reads it from the npm package, node_modules/@mediapipe/pose.
//
// Writes RECORDING/tracks/<camera>.json and RECORDING/person/<camera>/<frame>.png (the mask, 0-255).
// Each camera is one tracking sequence (MediaPipe follows the person from frame to frame); a frame
// where no person is found gets null landmarks and an empty mask, and is counted in the summary.
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { chromiumArgs, chromiumPath, root } from '../tests/web/harness.mjs';

const HELP = `usage: node scripts/track-recording.mjs RECORDING [--model full|lite|heavy] [--cameras a,b] [--frames N]

  RECORDING      a folder written by splatcast-train import (recording.json, images/)
  --model M      MediaPipe Pose's full (default), lite or heavy model (heavy: about 2.3x full's time)
  --cameras L    only these cameras, comma-separated
  --frames N     only the first N frames (a quick look)
`;

function parseArgs(argv) {
  const o = { model: 'full', cameras: null, frames: 0, dir: null };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => { if (i + 1 >= argv.length) fail(`${a} needs a value`); return argv[++i]; };
    if (a === '--help' || a === '-h') { process.stdout.write(HELP); process.exit(0); }
    else if (a === '--model') o.model = value();
    else if (a === '--cameras') o.cameras = value().split(',').filter(Boolean);
    else if (a === '--frames') o.frames = Number(value());
    else if (a.startsWith('-')) fail(`unknown flag ${a}`);
    else if (!o.dir) o.dir = a;
    else fail(`one RECORDING only (got ${a} too)`);
  }
  if (!o.dir) fail('name the RECORDING folder');
  if (!['full', 'lite', 'heavy'].includes(o.model)) fail('--model: full, lite or heavy');
  if (!Number.isInteger(o.frames) || o.frames < 0) fail('--frames: a whole number');
  return o;
}

function fail(message) {
  process.stderr.write(`track-recording: ${message}\n\n${HELP}`);
  process.exit(2);
}

const MIME = { '.js': 'text/javascript', '.wasm': 'application/wasm', '.png': 'image/png', '.data': 'application/octet-stream',
  '.binarypb': 'application/octet-stream', '.tflite': 'application/octet-stream', '.html': 'text/html' };

async function main() {
  const o = parseArgs(process.argv.slice(2));
  const recFile = path.join(o.dir, 'recording.json');
  if (!fs.existsSync(recFile)) { process.stderr.write(`track-recording: ${recFile} is missing (run splatcast-train import first)\n`); process.exit(1); }
  const rec = JSON.parse(fs.readFileSync(recFile, 'utf8'));
  if (rec.format !== 'splatcast-recording') { process.stderr.write(`track-recording: ${recFile} is not a splatcast recording\n`); process.exit(1); }
  const vendor = path.join(root, 'client-web/vendor/mediapipe-pose');
  if (!fs.existsSync(path.join(vendor, 'pose.js'))) {
    process.stderr.write(`track-recording: ${vendor} is missing (deploy/install-deps.sh copies MediaPipe Pose there)\n`);
    process.exit(1);
  }
  const heavy = path.join(root, 'node_modules/@mediapipe/pose/pose_landmark_heavy.tflite');
  if (o.model === 'heavy' && !fs.existsSync(heavy)) {
    process.stderr.write(`track-recording: ${heavy} is missing (npm ci installs @mediapipe/pose; or --model full)\n`);
    process.exit(1);
  }
  let cameras = rec.cameras;
  if (o.cameras) {
    for (const id of o.cameras) if (!cameras.some((c) => c.id === id)) fail(`camera '${id}' is not in ${recFile}`);
    cameras = cameras.filter((c) => o.cameras.includes(c.id));
  }
  const frames = o.frames ? Math.min(o.frames, rec.frames) : rec.frames;

  const browser = await chromium.launch({ executablePath: chromiumPath, headless: true, args: chromiumArgs });
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  // Everything the page loads comes from this machine: the vendored model and the recording's frames.
  await page.route('**/*', async (route) => {
    const url = new URL(route.request().url());
    let file = null;
    if (url.hostname !== 'track.invalid') return route.abort();
    if (url.pathname === '/') return route.fulfill({ contentType: 'text/html', body: '<!doctype html><meta charset="utf-8"><body></body>' });
    if (url.pathname === '/vendor/pose_landmark_heavy.tflite') file = heavy;
    else if (url.pathname.startsWith('/vendor/')) file = path.join(vendor, path.basename(url.pathname));
    else if (url.pathname.startsWith('/images/')) {
      const [, , cam, name] = url.pathname.split('/');
      if (cameras.some((c) => c.id === cam) && /^\d{5}\.png$/.test(name)) file = path.join(o.dir, 'images', cam, name);
    }
    if (!file || !fs.existsSync(file)) return route.fulfill({ status: 404, body: 'not found' });
    return route.fulfill({ contentType: MIME[path.extname(file)] || 'application/octet-stream', body: fs.readFileSync(file) });
  });
  await page.goto('http://track.invalid/');
  await page.addScriptTag({ url: '/vendor/pose.js' });
  await page.evaluate(async (model) => {
    const pose = new globalThis.Pose({ locateFile: (f) => `/vendor/${f}` });
    pose.setOptions({ modelComplexity: { lite: 0, full: 1, heavy: 2 }[model], smoothLandmarks: false, enableSegmentation: true, smoothSegmentation: false,
      minDetectionConfidence: 0.5, minTrackingConfidence: 0.5, selfieMode: false });
    pose.onResults((r) => { window.__results = r; });
    await pose.initialize();
    window.__pose = pose;
    // One frame: its landmarks in pixels (x, y, visibility) and its mask as a PNG data URL.
    window.__track = async (url) => {
      const img = new Image();
      img.src = url;
      await img.decode();
      window.__results = null;
      await pose.send({ image: img });
      const r = window.__results;
      const w = img.naturalWidth, h = img.naturalHeight;
      const canvas = document.createElement('canvas');
      canvas.width = w;
      canvas.height = h;
      const g = canvas.getContext('2d');
      g.fillStyle = 'black';
      g.fillRect(0, 0, w, h);
      let landmarks = null;
      if (r?.poseLandmarks) {
        landmarks = r.poseLandmarks.map((p) => [p.x * w, p.y * h, p.visibility ?? 0]);
        if (r.segmentationMask) g.drawImage(r.segmentationMask, 0, 0, w, h);
      }
      // The mask's confidence is in its channels (drawn as white on black): keep one, as grey.
      const px = g.getImageData(0, 0, w, h);
      for (let i = 0; i < px.data.length; i += 4) {
        px.data[i + 1] = px.data[i + 2] = px.data[i];
        px.data[i + 3] = 255;
      }
      g.putImageData(px, 0, 0);
      return { landmarks, mask: canvas.toDataURL('image/png') };
    };
  }, o.model);

  const t0 = Date.now();
  const summary = [];
  fs.mkdirSync(path.join(o.dir, 'tracks'), { recursive: true });
  for (const cam of cameras) {
    const tc = Date.now();
    await page.evaluate(() => window.__pose.reset());
    const maskDir = path.join(o.dir, 'person', cam.id);
    fs.mkdirSync(maskDir, { recursive: true });
    const out = { format: 'splatcast-track', version: 1, camera: cam.id, model: `mediapipe-pose-${o.model}`, width: cam.width, height: cam.height, frames: [] };
    let missing = 0;
    for (let k = 0; k < frames; k++) {
      const name = `${String(k).padStart(5, '0')}.png`;
      const r = await page.evaluate((url) => window.__track(url), `/images/${cam.id}/${name}`);
      if (!r.landmarks) missing++;
      out.frames.push({ frame: k, landmarks: r.landmarks && r.landmarks.map((l) => l.map((v) => Math.round(v * 1000) / 1000)) });
      fs.writeFileSync(path.join(maskDir, name), Buffer.from(r.mask.split(',')[1], 'base64'));
      if ((k + 1) % 20 === 0) process.stderr.write(`  ${cam.id}: ${k + 1}/${frames} frames\n`);
    }
    // Written whole, then renamed: a reader never sees half a track.
    const file = path.join(o.dir, 'tracks', `${cam.id}.json`);
    fs.writeFileSync(`${file}.tmp`, JSON.stringify(out));
    fs.renameSync(`${file}.tmp`, file);
    const ms = (Date.now() - tc) / frames;
    summary.push({ camera: cam.id, frames, missing, ms });
    process.stderr.write(`track-recording: ${cam.id}: ${frames - missing}/${frames} frames with a person, ${ms.toFixed(0)} ms a frame\n`);
  }
  await browser.close();
  if (errors.length) process.stderr.write(`track-recording: the page reported: ${errors.slice(0, 3).join('; ')}\n`);
  const total = summary.reduce((s, c) => s + c.frames, 0);
  console.log(`track-recording: ${summary.length} cameras, ${total} frames in ${((Date.now() - t0) / 1000).toFixed(1)} s (MediaPipe Pose ${o.model})`);
  for (const s of summary) if (s.missing) console.log(`  ${s.camera}: no person in ${s.missing} of ${s.frames} frames`);
}

main().catch((e) => { process.stderr.write(`track-recording: ${e.stack || e.message}\n`); process.exit(1); });
