#!/usr/bin/env node
// Browser client benchmark, against the peers, in one headless Chromium (WebGPU and WebGL2 both on
// SwiftShader here): the INRIA donut PLY at 1280×720 from one camera in Splatcast's two raster
// paths and in three open-source web splat viewers (GaussianSplats3D, gsplat.js, Spark — npm dev
// dependencies of this bench, driven by bench/peers/viewers.js), and the 200K demo avatar at
// 1920×1080 — decoded, sorted and splatted every frame (a new walk pose each frame), which the
// peers never do. Viewers are measured in interleaved rounds (this VM's timings drift); every
// screenshot is checked to show something. Baselines in the same run: the CPU reference and the
// Vulkan renderer (lavapipe), both paths, through `splatcast render`.
//
//   node bench/bench_web.mjs [--rounds 3] [--frames 3] [--no-tiles] [--only quads,f16,tiles,mkkellogg,gsplatjs,spark,avatar]
//                            [--donut 1280x720] [--avatar 1920x1080] [--model FILE.sca]
//
// Prints Markdown tables; writes them with the raw numbers to build/bench-web.json and the
// screenshots to build/release/web-tests/bench/.
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { PNG } from 'pngjs';
import { bin, build, launchBrowser, openPage, root, run, sharedData, startServer, workDir } from '../tests/web/harness.mjs';

const argv = process.argv.slice(2);
const opt = (name, def) => { const i = argv.indexOf(`--${name}`); return i >= 0 ? argv[i + 1] : def; };
if (argv.includes('--help')) {
  console.log(fs.readFileSync(new URL(import.meta.url), 'utf8').split('\n').slice(1, 15).map((l) => l.replace(/^\/\/ ?/, '')).join('\n'));
  process.exit(0);
}
const size = (text) => { const [w, h] = text.split('x').map(Number); return { width: w, height: h }; };
const rounds = Number(opt('rounds', 3)), frames = Number(opt('frames', 3));
const donutSize = size(opt('donut', '1280x720')), avatarSize = size(opt('avatar', '1920x1080'));
const only = opt('only', `quads,f16,${argv.includes('--no-tiles') ? '' : 'tiles,'}mkkellogg,gsplatjs,spark,avatar`).split(',').filter(Boolean);
const PEERS = ['mkkellogg', 'gsplatjs', 'spark'];
const PEER_LABELS = { mkkellogg: 'GaussianSplats3D', gsplatjs: 'gsplat.js', spark: 'Spark' };
const work = workDir('bench');
const log = (...a) => console.error(`bench-web [${new Date().toISOString().slice(11, 19)}]`, ...a);
const median = (v) => { const s = [...v].sort((a, b) => a - b); return s.length ? (s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2) : NaN; };
const pkgVersion = (name) => JSON.parse(fs.readFileSync(path.join(root, 'node_modules', name, 'package.json'), 'utf8')).version;

// ---- content: the donut, and the 200K demo avatar (built here unless --model gives one)
const ply = path.join(sharedData, 'donut_inria.ply');
const avatars = path.join(work, 'avatars');
fs.mkdirSync(avatars);
const model = path.join(avatars, 'demo.sca');
if (opt('model')) fs.copyFileSync(opt('model'), model);
else run(bin.splatcast, ['make-demo', '-o', model]);

// ---- a static server for the peer pages, the four npm packages they import, and the PLY
const served = { '/peers/': path.join(root, 'bench/peers') };
for (const p of ['three', '@mkkellogg/gaussian-splats-3d', 'gsplat', '@sparkjsdev/spark']) served[`/npm/${p}/`] = path.join(root, 'node_modules', p);
const MIME = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.wasm': 'application/wasm', '.json': 'application/json' };
const statics = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://x');
  let file = url.pathname === '/donut.ply' ? ply : null;
  for (const [prefix, dir] of Object.entries(served)) {
    if (!url.pathname.startsWith(prefix)) continue;
    const f = path.resolve(dir, decodeURIComponent(url.pathname.slice(prefix.length)));
    if (f.startsWith(dir + path.sep)) file = f;
  }
  const headers = { 'Access-Control-Allow-Origin': '*', 'Cache-Control': 'no-store' };
  if (!file || !fs.existsSync(file) || !fs.statSync(file).isFile()) { res.writeHead(404, headers); res.end(); return; }
  res.writeHead(200, { ...headers, 'Content-Type': MIME[path.extname(file)] || 'application/octet-stream' });
  fs.createReadStream(file).pipe(res);
});
await new Promise((r) => statics.listen(0, '127.0.0.1', r));
const base = `http://127.0.0.1:${statics.address().port}`;

// The fraction of a screenshot's pixels that differ from its corner (the background).
function covered(file) {
  const png = PNG.sync.read(fs.readFileSync(file));
  const d = png.data;
  let n = 0;
  for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - d[0]) + Math.abs(d[i + 1] - d[1]) + Math.abs(d[i + 2] - d[2]) > 48) n++;
  return n / (png.width * png.height);
}

const server = await startServer({ avatars, logFile: path.join(work, 'server.log') });
const browser = await launchBrowser();
const chromiumVersion = browser.version();
const viewers = [];
let donutCamera = null;
try {
  const context = await browser.newContext();
  // Splatcast's scene mode frames the donut; its camera is the one every viewer gets.
  // quads: the blend target the page picks for this adapter (RGBA32F on SwiftShader); f16: the
  // quads into RGBA16F, what a GPU gets; tiles: the exact compute path.
  const paths = { quads: 'raster=quads', f16: 'raster=quads&target=f16', tiles: 'raster=tiles' };
  for (const [raster, query] of Object.entries(paths)) {
    if (!only.includes(raster)) continue;
    const page = await openPage(context, `${server.url}/?room=none&${query}&scene=${encodeURIComponent(`${base}/donut.ply`)}&width=${donutSize.width}&height=${donutSize.height}`);
    await page.waitForFunction(() => /^scene .*: [\d,]+ Gaussians/.test(document.getElementById('mode').textContent), null, { timeout: 300000 });
    log(`splatcast ${raster}: warm-up frame of the donut`);
    const warm = await page.evaluate((o) => window.splatcast.renderScene(o), { azimuth: 35, elevation: 30, ...donutSize, fov: 40 });
    donutCamera = donutCamera || warm.camera;
    const frame = async () => {
      const t0 = Date.now();
      const r = await page.evaluate((o) => window.splatcast.renderScene(o), { azimuth: 35, elevation: 30, ...donutSize, fov: 40 });
      const stats = await page.evaluate(() => window.splatcast.stats().gpu);
      return { ms: Date.now() - t0, keys: r.pairs, gpu: stats };
    };
    const { quadFormat } = await page.evaluate(() => window.splatcast.stats());
    const label = raster === 'tiles' ? 'Splatcast, tiles' : `Splatcast, quads into ${quadFormat}`;
    viewers.push({ name: `splatcast-${raster}`, label, content: 'donut', size: donutSize, page, frame, rounds: [] });
  }
  if (!donutCamera) throw new Error('the donut camera comes from a Splatcast page: keep quads or tiles in --only');
  // OpenCV world-to-camera rows (right, down, forward) → the eye and a target for the peers.
  const m = donutCamera.worldToCamera;
  const rows = [0, 1, 2].map((r) => [m[4 * r], m[4 * r + 1], m[4 * r + 2]]);
  const t = [m[3], m[7], m[11]];
  const eye = [0, 1, 2].map((c) => -(rows[0][c] * t[0] + rows[1][c] * t[1] + rows[2][c] * t[2]));
  const peerCamera = { ...donutSize, fovY: 2 * Math.atan(0.5 * donutSize.height / donutCamera.fy) * 180 / Math.PI, eye,
    target: eye.map((e, c) => e + rows[2][c]), near: 0.001, far: 100, plyUrl: `${base}/donut.ply` };
  for (const name of PEERS) {
    if (!only.includes(name)) continue;
    const page = await context.newPage();
    await page.setViewportSize({ width: donutSize.width, height: donutSize.height });
    await page.goto(`${base}/peers/index.html?viewer=${name}`);
    const ready = await page.evaluate(() => window.peer);
    if (!ready.ok) throw new Error(`${name}: ${ready.error}`);
    const info = await page.evaluate((c) => window.peerViewer.load(c), peerCamera);
    log(`${name}: loaded ${info.splats} splats in ${info.loadMs.toFixed(0)} ms`);
    const frame = async () => ({ ms: await page.evaluate(() => { const t0 = performance.now(); window.peerViewer.frame(); return performance.now() - t0; }) });
    viewers.push({ name, label: `${PEER_LABELS[name]} ${pkgVersion(name === 'mkkellogg' ? '@mkkellogg/gaussian-splats-3d' : name === 'spark' ? '@sparkjsdev/spark' : 'gsplat')}`,
      content: 'donut', size: donutSize, page, frame, peer: true, rounds: [] });
  }
  if (only.includes('avatar')) {
    for (const raster of ['quads', 'tiles']) {
      if (raster === 'tiles' && !only.includes('tiles')) continue;
      const page = await openPage(context, `${server.url}/?room=bench&raster=${raster}&width=${avatarSize.width}&height=${avatarSize.height}`);
      const contentId = (await page.evaluate(() => window.splatcast.avatars()))[0].contentId;
      log(`splatcast ${raster}: the avatar's warm-up`);
      await page.evaluate((o) => window.splatcast.bench(o), { frames: 1, ...avatarSize, contentId, motion: 'walk' });
      const frame = async () => {
        const b = await page.evaluate((o) => window.splatcast.bench(o), { frames: 1, ...avatarSize, contentId, motion: 'walk' });
        return { ms: b.ms[0], keys: b.pairs, gpu: b.gpu };
      };
      const { quadFormat } = await page.evaluate(() => window.splatcast.stats());
      viewers.push({ name: `splatcast-avatar-${raster}`, label: raster === 'tiles' ? 'Splatcast, tiles' : `Splatcast, quads into ${quadFormat}`,
        content: 'avatar', size: avatarSize, page, frame, rounds: [] });
    }
  }

  for (let round = 1; round <= rounds; round++) {
    for (const v of viewers) {
      await v.page.bringToFront();
      const got = [];
      for (let f = 0; f < frames; f++) got.push(await v.frame());
      v.rounds.push(got);
      log(`round ${round} ${v.name}: ${got.map((g) => g.ms.toFixed(0)).join(', ')} ms`);
    }
  }
  for (const v of viewers) {
    const shot = path.join(work, `${v.name}.png`);
    const box = await v.page.locator('#canvas').boundingBox();
    await v.page.screenshot({ path: shot, timeout: 300000, clip: { x: Math.round(box.x), y: Math.round(box.y), width: v.size.width, height: v.size.height } });
    v.covered = covered(shot);
    if (!(v.covered > 0.01)) throw new Error(`${v.name}: the screenshot ${shot} shows nothing (${(100 * v.covered).toFixed(2)}% covered): no timing`);
  }
} finally {
  await browser.close();
  await server.stop();
  statics.close();
}

// ---- baselines: `splatcast render` (its own timing of one frame), same cameras
const camFile = path.join(work, 'donut-camera.json');
fs.writeFileSync(camFile, JSON.stringify({ ...donutCamera, world_to_camera: donutCamera.worldToCamera }));
const baselines = [];
for (const [content, args, s] of [['donut', [ply, '--camera', camFile], donutSize],
  ['avatar', [model, '--motion', 'walk', '--frame', '10', '--fixed-camera', '--width', String(avatarSize.width), '--height', String(avatarSize.height)], avatarSize]]) {
  for (const [label, extra] of [['CPU reference (2 threads)', ['--backend', 'cpu']], ['Vulkan quads (lavapipe)', ['--backend', 'vulkan', '--raster', 'quads']],
    ['Vulkan tiles (lavapipe)', ['--backend', 'vulkan', '--raster', 'tiles']]]) {
    const r = spawnSync(bin.splatcast, ['render', ...args, '-o', path.join(work, `${content}-${baselines.length}.png`), ...extra], { encoding: 'utf8' });
    if (r.status !== 0) throw new Error(`splatcast render failed: ${r.stderr}`);
    const out = r.stdout + r.stderr;
    const cpu = /decode ([\d.]+) ms, raster ([\d.]+) ms/.exec(out);
    const vk = /GPU ([\d.]+) ms/.exec(out);
    baselines.push({ content, size: s, label, ms: cpu ? Number(cpu[1]) + Number(cpu[2]) : Number(vk[1]) });
  }
}

// ---- report
const f0 = (x) => (Number.isFinite(x) ? x.toLocaleString('en', { maximumFractionDigits: 0 }) : '–');
const rowsOut = viewers.map((v) => {
  const all = v.rounds.flat();
  const stage = (k) => median(all.filter((g) => g.gpu && Number.isFinite(g.gpu[k])).map((g) => g.gpu[k]));
  return { name: v.name, label: v.label, content: v.content, size: `${v.size.width}x${v.size.height}`, peer: !!v.peer,
    rounds: v.rounds.map((r) => median(r.map((g) => g.ms))), median: median(all.map((g) => g.ms)), covered: v.covered,
    stages: { decode: stage('decode'), project: stage('project'), sort: stage('sort'), raster: stage('raster') },
    keys: all.at(-1)?.keys };
});
const peerRows = rowsOut.filter((r) => r.peer);
const best = peerRows.length ? peerRows.reduce((a, b) => (a.median <= b.median ? a : b)) : null;
const lines = [
  `Chromium ${chromiumVersion}, headless, WebGPU and WebGL2 on SwiftShader (this machine's CPU); ${rounds} interleaved rounds of ${frames} frames; median ms/frame. Splatcast's frame: one submit awaited; the avatar's includes decoding a new pose. Peers' frame: a forced render + gl.finish + 1-pixel read (their sorts run on CPU workers and do not re-run at a fixed camera).`,
  '',
  `| content | viewer | ${Array.from({ length: rounds }, (_, i) => `round ${i + 1}`).join(' | ')} | median ms/frame | vs best peer | decode | project | sort | raster | keys sorted | screenshot covered |`,
  `|---|---|${'---:|'.repeat(rounds)}---:|---:|---:|---:|---:|---:|---:|---:|`,
  ...rowsOut.map((r) => `| ${r.content} ${r.size} | ${r.label} | ${r.rounds.map(f0).join(' | ')} | ${f0(r.median)} | ${best ? `${(r.median / best.median).toFixed(2)}×` : '–'} | ${f0(r.stages.decode)} | ${f0(r.stages.project)} | ${f0(r.stages.sort)} | ${f0(r.stages.raster)} | ${r.keys ? r.keys.toLocaleString('en') : '–'} | ${(100 * r.covered).toFixed(1)}% |`),
  '',
  'Baselines, same run (`splatcast render`, one frame, its own timing):',
  '',
  '| content | renderer | ms/frame |',
  '|---|---|---:|',
  ...baselines.map((b) => `| ${b.content} ${b.size.width}x${b.size.height} | ${b.label} | ${f0(b.ms)} |`),
];
if (best) lines.push('', `best peer: ${best.label}, ${f0(best.median)} ms/frame`);
console.log(lines.join('\n'));
fs.writeFileSync(path.join(build, '../bench-web.json'), JSON.stringify({ when: new Date().toISOString(), rounds, frames, rows: rowsOut, baselines, report: lines }, null, 2));
