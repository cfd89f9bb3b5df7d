#!/usr/bin/env node
// Camera presence, measured (issue 23): one headless Chromium whose fake camera plays a rendered
// video of the trained demo avatar (as tests/web/camera.test.mjs), a viewer page in the room, and
// in turn: a page publishing the built-in walk (the baseline: no camera, no tracking) and camera
// pages with MediaPipe's lite and full models (the face read too, as a user gets it), and the lite
// model without the face. Per publisher: the tracker's ms per frame (body, then face) and rate, the
// landmark solver's µs per frame in the page, and the viewer's capture → arrival latency (capture
// time = the camera frame's time, so tracking is inside it) and capture → render. SwiftShader here: a CPU.
//
//   node bench/bench_camera.mjs [--seconds 20]
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { bin, chromiumArgs, chromiumPath, openPage, pngToY4m, root, run, sharedData, startServer, waitFor, workDir } from '../tests/web/harness.mjs';

const argv = process.argv.slice(2);
const seconds = Number(argv[argv.indexOf('--seconds') + 1] || 20) || 20;
const work = workDir('bench-camera');
const avatars = path.join(work, 'avatars');
fs.mkdirSync(avatars);
const model = path.join(root, 'assets/demo-avatar.sca');
fs.copyFileSync(model, path.join(avatars, 'demo.sca'));
const spt = path.join(work, 'walk.spt');
run(bin.splatcast, ['convert', path.join(sharedData, 'walk_120fps.bvh'), spt]);
const png = path.join(work, 'person.png');
run(bin.splatcast, ['render', model, '-o', png, '--pose-file', spt, '--frame', '40', '--width', '360', '--height', '480', '--distance', '3.2']);
const y4m = path.join(work, 'person.y4m');
pngToY4m(png, y4m, 10);

const server = await startServer({ avatars, logFile: path.join(work, 'server.log') });
const browser = await chromium.launch({ executablePath: chromiumPath, headless: true,
  args: [...chromiumArgs, '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream', `--use-file-for-fake-video-capture=${y4m}`] });
const context = await browser.newContext();
const rows = [];
try {
  for (const [label, query] of [['built-in walk (baseline)', 'publish=walk'], ['camera, lite model', 'publish=camera&tracker=lite'],
    ['camera, full model', 'publish=camera&tracker=full'], ['camera, lite model, no face', 'publish=camera&tracker=lite&face=0']]) {
    const room = `bench${rows.length}`;
    const viewer = await openPage(context, `${server.url}/?room=${room}&width=160&height=120&identity=viewer`);
    const pub = await openPage(context, `${server.url}/?room=${room}&width=160&height=120&identity=pub&${query}`);
    await waitFor(viewer, () => window.splatcast.participants().some((p) => p.identity === 'pub-pub' && p.frames >= 3), null,
      { timeout: 180000, what: `frames from ${label}` });
    await viewer.waitForTimeout(seconds * 1000);
    const v = await viewer.evaluate(() => window.splatcast.stats());
    const t = (await pub.evaluate(() => window.splatcast.stats())).tracker;
    const frames = (await viewer.evaluate(() => window.splatcast.participants())).find((p) => p.identity === 'pub-pub').frames;
    rows.push({ label, trackerMs: t?.ms, fps: t?.fps, solveUs: t?.solveUs, faceMs: t?.face?.ms, latencyMs: v.latencyMs, latencyP95Ms: v.latencyP95Ms,
      playoutMs: v.playoutDelayMs, renderMs: 1000 / (v.fps || Infinity), frames });
    console.error(`bench-camera: ${label}: ${JSON.stringify(rows.at(-1))}`);
    await pub.close();
    await viewer.close();
  }
} finally {
  await browser.close();
  await server.stop();
}
const f = (x, d = 1) => (Number.isFinite(x) ? x.toFixed(d) : '–');
// Capture → the viewer's render: the arrival latency, the viewer's playout delay (it plays poses
// that far behind real time, interpolating) and half a viewer frame on average until the next draw.
console.log(`\n| publisher (${seconds} s each, SwiftShader) | tracker ms/frame (body) | face ms/frame | tracked frames/s | solver µs/frame (page) | capture → viewer arrival, median ms | p95 ms | → viewer render, median ms | frames received |`);
console.log('|---|---:|---:|---:|---:|---:|---:|---:|---:|');
for (const r of rows) {
  const render = r.latencyMs + r.playoutMs + r.renderMs / 2;
  console.log(`| ${r.label} | ${f(r.trackerMs, 0)} | ${f(r.faceMs, 0)} | ${f(r.fps)} | ${f(r.solveUs, 0)} | ${f(r.latencyMs)} | ${f(r.latencyP95Ms)} | ${f(render)} | ${r.frames} |`);
}
