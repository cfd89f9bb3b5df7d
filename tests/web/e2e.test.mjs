// End to end in a real browser: splatcast-server (demo avatar + demo motion) and Debian's
// Chromium (WebGPU on SwiftShader) driven by playwright-core. What the browser renders is compared
// with the CPU reference (`splatcast render`); stats, a second publishing page, a corrupted model
// and a server restart are checked through the page's own state and the server's metrics.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { packedLayout } from '../../client-web/src/model_pack.js';
import { halfToFloat } from '../../client-web/src/pose.js';
import {
  bin, launchBrowser, openPage, psnr, readPng, readPoseTrack, run, sharedData, startServer, waitFor, workDir,
} from './harness.mjs';

const work = workDir('e2e');
const avatars = path.join(work, 'avatars');
const logs = [];
let server, browser, context, page;
let contentId;

const dump = () => { if (process.exitCode || logs.some((l) => l.includes('pageerror'))) console.log(logs.slice(-60).join('\n')); };

before(async () => {
  fs.mkdirSync(avatars);
  // Served packed (docs/model-packing.md), as `make run` serves its avatars: the page expands it,
  // and the CPU reference below reads the same file.
  run(bin.splatcast, ['make-demo', '-o', path.join(work, 'demo-f16.sca'), '--gaussians', '30000', '--nodes', '2000', '--kept', '3000']);
  run(bin.splatcast, ['pack', path.join(work, 'demo-f16.sca'), path.join(avatars, 'demo.sca')]);
  server = await startServer({ avatars, args: ['--demo-room', 'demo', '--demo-motion', 'walk'], logFile: path.join(work, 'server.log') });
  browser = await launchBrowser();
  context = await browser.newContext();
  page = await openPage(context, `${server.url}/?room=demo&width=320&height=240&identity=viewer`, logs);
  contentId = (await page.evaluate(() => window.splatcast.avatars()))[0].contentId;
});

after(async () => {
  dump();
  await browser?.close();
  await server?.stop();
});

test('(a) the canvas for a test-controlled pose and camera matches the CPU reference (PSNR >= 40 dB), on both raster paths', async () => {
  // Pose: frame 40 of a real BVH walk retargeted by the C++ core; camera: an orbit from the side.
  const spt = path.join(work, 'walk.spt');
  run(bin.splatcast, ['convert', path.join(sharedData, 'walk_120fps.bvh'), spt]);
  const pose = [...readPoseTrack(spt, halfToFloat).frames[40]];
  const camera = { width: 384, height: 320, fx: 430, fy: 430, cx: 192.5, cy: 161, worldToCamera: [] };
  // Eye at (2.2, 1.3, 2.0) looking at (root x, 0.9, root z): built here so the test owns the numbers.
  const eye = [pose[0] + 2.2, 1.3, pose[2] + 2.0], target = [pose[0], 0.9, pose[2]];
  const f = target.map((t, i) => t - eye[i]);
  const n = (v) => { const l = Math.hypot(...v); return v.map((x) => x / l); };
  const fw = n(f);
  const right = n([fw[1] * 0 - fw[2] * 1, fw[2] * 0 - fw[0] * 0, fw[0] * 1 - fw[1] * 0]);
  const down = [fw[1] * right[2] - fw[2] * right[1], fw[2] * right[0] - fw[0] * right[2], fw[0] * right[1] - fw[1] * right[0]];
  for (const row of [right, down, fw]) camera.worldToCamera.push(...row, -(row[0] * eye[0] + row[1] * eye[1] + row[2] * eye[2]));
  const camFile = path.join(work, 'camera.json');
  fs.writeFileSync(camFile, JSON.stringify({ ...camera, world_to_camera: camera.worldToCamera }));

  const cpu = path.join(work, 'cpu.png');
  run(bin.splatcast, ['render', path.join(avatars, 'demo.sca'), '-o', cpu, '--pose-file', spt, '--frame', '40', '--camera', camFile]);
  // The default sorted-quad path on the main page (its blend target chosen for the adapter: RGBA32F
  // on SwiftShader), the quads into RGBA16F (what GPUs get) and the exact tile path on pages of their own.
  const f16 = await openPage(context, `${server.url}/?room=demo&width=320&height=240&identity=viewer-f16&target=f16`, logs);
  const tiles = await openPage(context, `${server.url}/?room=demo&width=320&height=240&identity=viewer-tiles&raster=tiles`, logs);
  for (const [name, p, mode] of [['quads', page, /\(quads, rgba32float\)/], ['quads-f16', f16, /\(quads, rgba16float\)/], ['tiles', tiles, /\(tiles\)/]]) {
    await waitFor(p, () => window.splatcast.participants().some((x) => x.status === 'live'), null, { what: 'the demo avatar' });
    assert.match(await p.locator('#mode').textContent(), mode);
    const out = await p.evaluate((a) => window.splatcast.renderFixed(a), { contentId, pose, camera });
    assert.ok(out.pairs > 1000, `${name}: the frame sorted ${out.pairs} keys`);
    const box = await p.locator('#canvas').boundingBox();
    const shot = path.join(work, `webgpu-${name}.png`);
    await p.screenshot({ path: shot, clip: { x: Math.round(box.x), y: Math.round(box.y), width: camera.width, height: camera.height } });
    const db = psnr(readPng(shot), readPng(cpu));
    console.log(`WebGPU (${name}) vs CPU reference: PSNR ${db.toFixed(2)} dB (${shot} vs ${cpu})`);
    assert.ok(db >= 40, `${name}: PSNR ${db.toFixed(2)} dB is below 40 dB`);
  }
  await f16.close();
  await tiles.close();
  // And the view is not trivially empty: the reference has avatar pixels.
  const ref = readPng(cpu);
  let covered = 0;
  for (let i = 0; i < ref.width * ref.height; i++) if (ref.data[4 * i] < 200 || ref.data[4 * i + 2] < 200) covered++;
  assert.ok(covered > 2000, `only ${covered} avatar pixels in the reference`);
  await page.evaluate(() => window.splatcast.resume());
});

test('(b) the stats show frames arriving and latency measured', async () => {
  await waitFor(page, () => {
    const s = window.splatcast.stats();
    return s.framesReceived > 40 && s.latencySamples >= 20 && Number.isFinite(s.latencyMs) && s.fps > 0 && Number.isFinite(s.rttMs);
  }, null, { what: 'frames, latency and rendering' });
  const s = await page.evaluate(() => window.splatcast.stats());
  assert.ok(s.latencyMs >= 0 && s.latencyMs < 5000, `latency ${s.latencyMs} ms`);
  assert.ok(s.bytesPerSecond > 0);
  // The page takes the fixed-point coding (docs/pose-coding.md): every delta found its reference,
  // and a frame costs well under the ~190 bytes of an f16 frame, control messages included.
  assert.equal(s.poseCoding, 'delta');
  assert.equal(s.deltasSkipped, 0);
  assert.ok(s.bytesReceived / s.framesReceived < 120, `${(s.bytesReceived / s.framesReceived).toFixed(1)} bytes a frame`);
  const text = await page.locator('#stats').textContent();
  assert.match(text, /latency \d+(\.\d)? ms/);
  assert.match(text, /frames in \d+\/s/);
  assert.match(text, /\d+ fps/);
  assert.equal(await page.locator('#status').getAttribute('data-state'), 'live');
});

test('(c) a second page publishing a BVH is seen by the first', async () => {
  const second = await openPage(context, `${server.url}/?room=demo&width=160&height=120&identity=dancer&name=Dancer`, logs);
  await second.locator('#bvh-input').setInputFiles(path.join(sharedData, 'mocapbank_clip.bvh'));
  await second.locator('#publish-button').click();
  await waitFor(second, () => /publishing mocapbank_clip\.bvh/.test(document.getElementById('publish-status').textContent), null,
    { what: 'the second page to publish' });
  await waitFor(page, () => window.splatcast.participants().some((p) => p.identity === 'dancer-pub' && p.streamId > 0 && p.frames > 20),
    null, { what: 'the first page to receive the BVH stream' });
  const list = await page.locator('#participants').textContent();
  assert.match(list, /Dancer/);
  assert.equal(await page.evaluate(() => window.splatcast.stats().avatars), 2);
  await second.close();
  await waitFor(page, () => !window.splatcast.participants().some((p) => p.identity === 'dancer-pub'), null,
    { what: 'the publisher to leave' });
});

test('(d) a corrupted model is rejected with a visible error', async () => {
  // A fresh profile (nothing cached) whose model bytes are damaged in transit.
  const ctx = await browser.newContext();
  await ctx.route('**/v1/models/**', async (route) => {
    const res = await route.fetch();
    const body = Buffer.from(await res.body());
    body[body.length - 100] ^= 0x5a;
    await route.fulfill({ response: res, body });
  });
  const bad = await openPage(ctx, `${server.url}/?room=demo&width=160&height=120`, logs);
  await waitFor(bad, () => window.splatcast.stats().models.rejected === 1, null, { what: 'the verification failure' });
  const banner = bad.locator('#error');
  assert.ok(await banner.isVisible());
  assert.match(await banner.textContent(), /failed verification/);
  const s = await bad.evaluate(() => window.splatcast.stats());
  assert.equal(s.avatars, 0, 'a rejected model must not be rendered');
  assert.ok(await bad.evaluate(() => window.splatcast.participants().some((p) => p.status === 'failed')));
  await ctx.close();
});

test('(d2) a model cut off after its first levels shows them as a preview, resumes where it stopped (Range) and refines in place', async () => {
  // The first answer ends after the head and two levels (as a connection lost midway, or a proxy
  // that cut it short); the page asks for the rest with a Range request, which this test holds
  // until it has seen the preview.
  const file = fs.readFileSync(path.join(avatars, 'demo.sca'));
  const parts = packedLayout(Uint8Array.from(file.subarray(0, 512))).parts;
  const cutAt = parts[2].end;
  const ctx = await browser.newContext();
  const ranges = [];
  let release;
  const held = new Promise((resolve) => { release = resolve; });
  await ctx.route('**/v1/models/**', async (route) => {
    const range = route.request().headers().range;
    if (!range) {
      const res = await route.fetch();
      return route.fulfill({ response: res, body: Buffer.from(await res.body()).subarray(0, cutAt) });
    }
    ranges.push(range);
    await held;
    return route.continue();
  });
  try {
    const p = await openPage(ctx, `${server.url}/?room=demo&width=320&height=240&identity=cut-viewer`, logs);
    await waitFor(p, () => {
      const s = window.splatcast.stats();
      return s.previewing === 1 && s.avatars === 1 && s.firstAvatarFrameMs > 0;
    }, null, { timeout: 120000, what: 'the preview of the first two levels drawn' });
    const before = await p.evaluate(() => ({ stats: window.splatcast.stats(), participants: window.splatcast.participants() }));
    assert.equal(before.stats.models.downloads, 0, 'not downloaded yet');
    assert.deepEqual(ranges, [`bytes=${cutAt}-`]);
    assert.ok(before.participants.some((x) => x.status === 'preview: 2 of 4 levels'), JSON.stringify(before.participants));
    const box = await p.locator('#canvas').boundingBox();
    const shot = path.join(work, 'preview-2-of-4.png');
    await p.screenshot({ path: shot, clip: { x: Math.round(box.x), y: Math.round(box.y), width: 320, height: 240 } });
    const img = readPng(shot);
    let covered = 0;
    for (let i = 0; i < img.width * img.height; i++) if (img.data[4 * i] < 200 || img.data[4 * i + 2] < 200) covered++;
    assert.ok(covered > 500, `only ${covered} avatar pixels in the preview`);
    console.log(`preview of 2 of 4 levels (${cutAt} of ${file.length} bytes): ${covered} avatar pixels (${shot})`);

    release();
    await waitFor(p, () => {
      const s = window.splatcast.stats();
      return s.previewing === 0 && s.fullQualityMs > 0 && window.splatcast.participants().some((x) => x.status === 'live');
    }, null, { timeout: 120000, what: 'the verified model in place of the preview' });
    const after = await p.evaluate(() => ({ stats: window.splatcast.stats(),
      marks: performance.getEntriesByType('mark').map((m) => m.name).filter((n) => n.startsWith('model-preview') || n.startsWith('avatar-added')) }));
    assert.equal(after.stats.models.rejected, 0);
    assert.equal(after.stats.models.downloads, 1);
    assert.equal(after.stats.models.downloadedBytes, file.length);
    assert.equal(after.stats.models.resumes, 1);
    assert.equal(ranges.length, 1, 'nothing downloaded twice');
    // Added once, from the preview; the verified model was written over it.
    assert.equal(after.marks.filter((m) => m.startsWith('avatar-added')).length, 1, after.marks.join(', '));
    assert.ok(after.marks.some((m) => /^model-preview \w+ 2\/4$/.test(m)), after.marks.join(', '));
  } finally {
    release();
    await ctx.close();
  }
});

test('(e) a server restart is survived by reconnecting, and the model is not downloaded again', async () => {
  const before = await page.evaluate(() => window.splatcast.stats());
  assert.equal(before.models.downloads, 1);
  const port = server.port;
  const exit = await server.stop();
  assert.equal(exit.code, 0);
  await waitFor(page, () => ['waiting', 'reconnecting'].includes(document.getElementById('status').dataset.state), null,
    { what: 'the page to notice the server is gone' });
  server = await startServer({ avatars, httpPort: port, args: ['--demo-room', 'demo', '--demo-motion', 'walk'], logFile: path.join(work, 'server.log') });
  const framesBefore = before.framesReceived;
  await waitFor(page, (n) => {
    const s = window.splatcast.stats();
    return s.state === 'live' && s.reconnects >= 1 && s.framesReceived > n + 30 && s.avatars === 1;
  }, framesBefore, { what: 'reconnection and frames from the new server' });
  const s = await page.evaluate(() => window.splatcast.stats());
  assert.equal(s.models.downloads, 1, 'the model was downloaded again');
  assert.equal(await server.metric('splatcast_model_bytes_served_total'), 0, 'the new server served model bytes');
  // A reload takes the model from the Cache API: nothing downloaded.
  await page.reload();
  assert.ok((await page.evaluate(() => window.splatcast.ready)).ok);
  await waitFor(page, () => window.splatcast.participants().some((p) => p.status === 'live'), null, { what: 'the avatar after a reload' });
  const r = await page.evaluate(() => window.splatcast.stats());
  assert.equal(r.models.downloads, 0);
  assert.equal(r.models.cacheHits, 1);
  assert.equal(await server.metric('splatcast_model_bytes_served_total'), 0);
});

test('static scene mode: the INRIA donut PLY matches the CPU reference (PSNR >= 40 dB)', async () => {
  const scene = await openPage(context, `${server.url}/?room=none&width=320&height=240`, logs);
  await scene.locator('#ply-input').setInputFiles(path.join(sharedData, 'donut_inria.ply'));
  await waitFor(scene, () => /scene donut_inria\.ply: 45,624 Gaussians/.test(document.getElementById('mode').textContent), null,
    { what: 'the PLY to load' });
  const { camera, pairs } = await scene.evaluate(() => window.splatcast.renderScene({ azimuth: 35, elevation: 30, width: 320, height: 256 }));
  assert.ok(pairs > 1000, `${pairs} tile pairs`);
  const camFile = path.join(work, 'donut-camera.json');
  fs.writeFileSync(camFile, JSON.stringify({ ...camera, world_to_camera: camera.worldToCamera }));
  const box = await scene.locator('#canvas').boundingBox();
  const shot = path.join(work, 'donut-webgpu.png');
  await scene.screenshot({ path: shot, clip: { x: Math.round(box.x), y: Math.round(box.y), width: camera.width, height: camera.height } });
  const cpu = path.join(work, 'donut-cpu.png');
  run(bin.splatcast, ['render', path.join(sharedData, 'donut_inria.ply'), '-o', cpu, '--camera', camFile]);
  const db = psnr(readPng(shot), readPng(cpu));
  console.log(`donut WebGPU vs CPU reference: PSNR ${db.toFixed(2)} dB`);
  assert.ok(db >= 40, `PSNR ${db.toFixed(2)} dB`);
  await scene.close();
});

test('on a phone (390x844, DPR 3, touch) the canvas fills the width, the panel folds, a pinch zooms and the avatar shows', async () => {
  const phone = await browser.newContext({ viewport: { width: 390, height: 844 }, deviceScaleFactor: 3, isMobile: true, hasTouch: true });
  try {
    const p = await openPage(phone, `${server.url}/?room=demo&identity=phone&scale=0.35`, logs);
    await waitFor(p, () => window.splatcast.participants().some((x) => x.status === 'live'), null, { what: 'the demo avatar on the phone' });
    const box = await p.locator('#canvas').boundingBox();
    assert.ok(box.width >= 385 && box.width <= 390, `the canvas is ${box.width} CSS px wide on a 390 px screen`);
    assert.equal(await p.locator('#panel').isVisible(), false, 'the side panel is folded on a narrow screen');
    await p.locator('#panel-toggle').tap();
    assert.equal(await p.locator('#panel').isVisible(), true, 'the header button unfolds it');
    await p.locator('#panel-toggle').tap();
    const s = await p.evaluate(() => window.splatcast.stats());
    assert.equal(s.width, Math.round(box.width * 3 * 0.35), `image ${s.width}x${s.height} for ${box.width} CSS px at DPR 3, scale 0.35`);
    assert.match(s.size, /dpr 3 × scale 0.35/);
    // The walking avatar shows on the phone.
    await p.waitForTimeout(2000);
    // The stats overlay wraps inside the screen instead of running off its right edge.
    const overlay = await p.locator('#stats').boundingBox();
    assert.ok(overlay && overlay.x + overlay.width <= 390 + 0.5, `the stats overlay ends at ${overlay?.x + overlay?.width} CSS px on a 390 px screen`);
    const shot = path.join(work, 'phone.png');
    await p.screenshot({ path: shot, clip: box });
    const img = readPng(shot);
    let covered = 0;
    for (let i = 0; i < img.width * img.height; i++) if (img.data[4 * i] < 200 || img.data[4 * i + 2] < 200) covered++;
    assert.ok(covered > 0.02 * img.width * img.height, `only ${covered} avatar pixels of ${img.width * img.height} on the phone (${shot})`);
    // A pinch: two touch points spreading apart, through the browser's own touch input.
    const cdp = await phone.newCDPSession(p);
    const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
    const touch = (type, spread) => cdp.send('Input.dispatchTouchEvent', { type,
      touchPoints: type === 'touchEnd' ? [] : [{ x: cx - spread, y: cy, id: 1 }, { x: cx + spread, y: cy, id: 2 }] });
    const before = (await p.evaluate(() => window.splatcast.camera())).distance;
    await touch('touchStart', 40);
    for (let spread = 45; spread <= 80; spread += 5) await touch('touchMove', spread);
    await touch('touchEnd', 0);
    const after = (await p.evaluate(() => window.splatcast.camera())).distance;
    assert.ok(Math.abs(after - before * 40 / 80) < 0.05 * before, `a pinch from 80 to 160 px apart halves the distance: ${before} → ${after}`);
    // One finger orbits.
    const az = (await p.evaluate(() => window.splatcast.camera())).azimuth;
    await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: [{ x: cx, y: cy, id: 3 }] });
    for (let dx = 10; dx <= 80; dx += 10) await cdp.send('Input.dispatchTouchEvent', { type: 'touchMove', touchPoints: [{ x: cx + dx, y: cy, id: 3 }] });
    await cdp.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: [] });
    assert.ok(Math.abs((await p.evaluate(() => window.splatcast.camera())).azimuth - (az - 80 * 0.4)) < 1, 'one finger orbits');
  } finally {
    await phone.close();
  }
});

test('a refused token and a token for another room each show a clear message', async () => {
  const secret = path.join(work, 'secret');
  fs.writeFileSync(secret, 'a-test-secret-of-32-bytes-length!');
  const guarded = await startServer({ avatars, args: ['--secret-file', secret, '--demo-room', 'demo'], logFile: path.join(work, 'guarded.log') });
  try {
    const bad = await openPage(context, `${guarded.url}/?room=demo&width=160&height=120&token=not.a.token`, logs);
    await waitFor(bad, () => document.getElementById('status').dataset.state === 'refused', null, { what: 'the refusal' });
    assert.match(await bad.locator('#error').textContent(), /refused the session: the access token/);
    await bad.close();
    const token = run(bin.splatcast, ['token', '--room', 'elsewhere', '--identity', 'v', '--secret-file', secret]).trim();
    const other = await openPage(context, `${guarded.url}/?room=demo&width=160&height=120&token=${token}`, logs);
    await waitFor(other, () => document.getElementById('status').dataset.state === 'refused', null, { what: 'the room refusal' });
    assert.match(await other.locator('#error').textContent(), /PERMISSION_DENIED/);
    await other.close();
  } finally {
    await guarded.stop();
  }
});

test('without WebGPU the page says so', async () => {
  const { chromium } = await import('playwright-core');
  const plain = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true,
    args: ['--no-sandbox', '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-gpu'] });
  try {
    const p = await plain.newPage();
    await p.goto(`${server.url}/?room=demo`);
    const ready = await p.evaluate(() => window.splatcast.ready);
    assert.equal(ready.ok, false);
    assert.ok(await p.locator('#error').isVisible());
    assert.match(await p.locator('#error').textContent(), /WebGPU is (not available|present but no GPU adapter)/);
  } finally {
    await plain.close();
  }
});

// Last: no page of this file logged a WebGPU validation or out-of-memory error (uncaptured, or in
// the setup's error scopes) or an error the tests above did not provoke on purpose.
test('no page logged a WebGPU error or an unexpected console error', () => {
  const expected = [
    /model .* (hash|SHA-256)|does not hash|integrity/i,   // (d): the model damaged in transit
    /token|401|403|unauthori[sz]ed|not allowed|another room|for room/i,  // the refused tokens
    /WebSocket connection to .* failed|ERR_CONNECTION_REFUSED|reconnect/i,  // (e): the restart
    /Failed to load resource: the server responded with a status of (401|403)/i,  // the refused tokens
  ];
  const errors = logs.filter((l) => l.startsWith('[console.error]') || l.startsWith('[pageerror]'));
  const webgpu = errors.filter((l) => /webgpu/i.test(l));
  assert.deepEqual(webgpu, [], `WebGPU errors:\n${webgpu.join('\n')}`);
  const unexpected = errors.filter((l) => !expected.some((re) => re.test(l)));
  assert.deepEqual(unexpected, [], `unexpected console errors:\n${unexpected.join('\n')}`);
});
