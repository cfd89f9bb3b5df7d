#!/usr/bin/env node
// Browser client benchmark: FPS and GPU time per pass (WebGPU timestamp queries) of the WebGPU
// pipeline in headless Chromium, for the 200K demo avatar and the INRIA donut PLY scene at 1080p,
// with the CPU reference and the native Vulkan renderer measured in the same run as the baseline.
//
//   node bench/bench_web.mjs [--frames N] [--width W --height H] [--model FILE.sca]
//
// Prints a Markdown table (and writes it with the raw numbers to build/bench-web.json).
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { motionPose } from '../client-web/src/motion.js';
import { bin, build, launchBrowser, openPage, run, sharedData, startServer, workDir } from '../tests/web/harness.mjs';

const argv = process.argv.slice(2);
const opt = (name, def) => { const i = argv.indexOf(`--${name}`); return i >= 0 ? argv[i + 1] : def; };
if (argv.includes('--help')) {
  console.log('usage: node bench/bench_web.mjs [--frames N (default 3)] [--width 1920] [--height 1080] [--model demo.sca]');
  process.exit(0);
}
const frames = Number(opt('frames', 3));
const width = Number(opt('width', 1920)), height = Number(opt('height', 1080));
const work = workDir('bench');
const avatars = path.join(work, 'avatars');
fs.mkdirSync(avatars);
const model = path.join(avatars, 'demo.sca');
const given = opt('model', fs.existsSync(path.join(build, '../demo/demo.sca')) ? path.join(build, '../demo/demo.sca') : '');
if (given) fs.copyFileSync(given, model);
else run(bin.splatcast, ['make-demo', '-o', model]);

const log = (...a) => console.error('bench-web:', ...a);
const server = await startServer({ avatars, logFile: path.join(work, 'server.log') });
const browser = await launchBrowser();
const rows = [];
try {
  const context = await browser.newContext();
  const page = await openPage(context, `${server.url}/?room=bench&width=${width}&height=${height}`);
  const avatar = (await page.evaluate(() => window.splatcast.avatars()))[0];
  log(`avatar ${avatar.name}: ${avatar.sizeBytes} bytes; rendering ${frames} frames at ${width}x${height} (SwiftShader is slow: minutes)`);
  const pose = [...motionPose('walk', 10 / 30)];
  const a = await page.evaluate((o) => window.splatcast.bench(o), { frames, width, height, contentId: avatar.contentId, pose });
  rows.push({ what: `demo avatar (${(a.gaussians / 1000).toFixed(0)}K), walk frame 10`, backend: `WebGPU (${a.adapter})`, ...a });
  log('avatar done', JSON.stringify(a));

  const scenePage = await openPage(context, `${server.url}/?room=none&width=${width}&height=${height}`);
  await scenePage.locator('#ply-input').setInputFiles(path.join(sharedData, 'donut_inria.ply'));
  await scenePage.waitForFunction(() => /scene donut/.test(document.getElementById('mode').textContent), null, { timeout: 120000 });
  const s = await scenePage.evaluate((o) => window.splatcast.bench(o), { frames, width, height });
  rows.push({ what: 'donut_inria.ply (45.6K), framed', backend: `WebGPU (${s.adapter})`, ...s });
  log('scene done', JSON.stringify(s));
} finally {
  await browser.close();
  await server.stop();
}

// Baselines, same machine, same run: the CPU reference and the Vulkan renderer (lavapipe) through
// `splatcast render`, which prints its own timing of the frame.
const parse = (stderr) => {
  const cpu = /decode ([\d.]+) ms, raster ([\d.]+) ms/.exec(stderr);
  if (cpu) return { gpu: { decode: Number(cpu[1]), raster: Number(cpu[2]) }, msPerFrame: Number(cpu[1]) + Number(cpu[2]) };
  const vk = /GPU ([\d.]+) ms: decode ([\d.]+), sort ([\d.]+), raster ([\d.]+)/.exec(stderr);
  if (vk) return { gpu: { decode: Number(vk[2]), sort: Number(vk[3]), raster: Number(vk[4]), total: Number(vk[1]) }, msPerFrame: Number(vk[1]) };
  return null;
};
function timed(args) {
  const r = spawnSync(bin.splatcast, ['render', ...args, '--width', String(width), '--height', String(height)], { encoding: 'utf8' });
  if (r.status !== 0) throw new Error(`splatcast render failed: ${r.stderr}`);
  return parse(r.stdout + r.stderr);
}
for (const [what, args] of [
  [`demo avatar, walk frame 10`, [model, '--motion', 'walk', '--frame', '10', '--fixed-camera']],
  ['donut_inria.ply (45.6K), framed', [path.join(sharedData, 'donut_inria.ply')]],
]) {
  for (const backend of ['cpu', 'vulkan']) {
    const m = timed([...args, '-o', path.join(work, `${backend}-${rows.length}.png`), '--backend', backend]);
    if (m) rows.push({ what, backend: backend === 'cpu' ? 'CPU reference (2 threads)' : 'Vulkan (lavapipe)', fps: 1000 / m.msPerFrame, ...m });
  }
}

const f = (v, d = 1) => (Number.isFinite(v) ? v.toFixed(d) : '–');
const lines = [
  `Browser client at ${width}x${height}: headless Chromium (WebGPU on SwiftShader, on the CPU); ${frames} frames after a warm-up; GPU ms from timestamp queries (WebGPU) or the renderer's own timing (baselines, one frame).`,
  '',
  '| content | backend | frame ms | FPS | decode | project+scan+emit | sort | raster | pairs |',
  '|---|---|---:|---:|---:|---:|---:|---:|---:|',
  ...rows.map((r) => `| ${r.what} | ${r.backend} | ${f(r.msPerFrame)} | ${f(r.fps, 2)} | ${f(r.gpu?.decode)} | ${f(r.gpu?.project)} | ${f(r.gpu?.sort)} | ${f(r.gpu?.raster)} | ${r.pairs ? r.pairs.toLocaleString('en') : '–'} |`),
];
console.log(lines.join('\n'));
fs.writeFileSync(path.join(build, '../bench-web.json'), JSON.stringify({ width, height, frames, rows }, null, 2));
