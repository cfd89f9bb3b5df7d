#!/usr/bin/env node
// Time to join: how long a new viewer waits, from opening the room link to the first frame that
// shows the avatar posed, in the page `make run` serves (headless Chromium, WebGPU on SwiftShader,
// a fresh browser context each run: nothing cached). Each avatar is served as its f16 §6 file (the
// baseline, measured in the same run) and packed (docs/model-packing.md) — shown by the page once
// the whole file is in (?progressive=0, "packed") or level by level as it arrives ("progressive",
// the page's default) — with the time to full quality (the first frame with every avatar complete)
// beside the time to the first frame; the network throttled by
// Chromium (DevTools network emulation) or not; a desktop window or phone emulation (390×844 at
// DPR 3, as issue 26 measured). The network's share of the first frame is the throttled time minus
// the unthrottled one, same device, same encoding, same run.
//
//   node bench/bench_join.mjs [--runs 2] [--models trained,procedural] [--networks 10:40,50:20|none]
//                             [--devices desktop,phone]
//
// --room: a room of four different avatars instead (the trained demo, the real person, the 200K
// demo and a 30K procedural one), desktop: the first avatar's frame and the first frame with all four.
//
// A second table splits the unthrottled first frame into its steps (the page's performance marks):
// the page and WebGPU ready, the model downloaded, verified, read (a packed one expanded), and the
// first frame drawn (the decode pipelines, specialised on the model, are built when it is added).
//
// trained: assets/demo-avatar.sca (60K Gaussians); procedural: the 200K demo built here;
// NETWORK: Mbit/s down : ms round trip. Prints a Markdown table; screenshots of the first frames
// go to build/release/web-tests/join/.
import fs from 'node:fs';
import path from 'node:path';
import { bin, launchBrowser, root, run, startServer, workDir } from '../tests/web/harness.mjs';

const argv = process.argv.slice(2);
const opt = (name, def) => { const i = argv.indexOf(`--${name}`); return i >= 0 ? argv[i + 1] : def; };
if (argv.includes('--help')) {
  console.log(fs.readFileSync(new URL(import.meta.url), 'utf8').split('\n').slice(1, 16).map((l) => l.replace(/^\/\/ ?/, '')).join('\n'));
  process.exit(0);
}
const runs = Number(opt('runs', 2));
const models = opt('models', 'trained,procedural').split(',');
const networks = opt('networks', '10:40,50:20').split(',').filter((n) => n && n !== 'none')
  .map((n) => { const [mbit, rtt] = n.split(':').map(Number); return { mbit, rtt }; });
const devices = opt('devices', argv.includes('--room') ? 'desktop' : 'desktop,phone').split(',');
const room = argv.includes('--room');
const work = workDir('join');
const log = (...a) => console.error(`bench-join [${new Date().toISOString().slice(11, 19)}]`, ...a);
const median = (v) => { const s = [...v].sort((a, b) => a - b); return s.length ? s[Math.floor(s.length / 2)] : NaN; };

const DEVICES = {
  desktop: { viewport: { width: 1280, height: 720 }, deviceScaleFactor: 1 },
  phone: { viewport: { width: 390, height: 844 }, deviceScaleFactor: 3, isMobile: true, hasTouch: true },
};

// The avatars: each as f16 and packed, one server per file (only it in the room); or the room of four.
const sources = [];
if (room) {
  const files = { trained: path.join(root, 'assets/demo-avatar.sca'), real: path.join(root, 'assets/real-avatar.sca') };
  files.procedural = path.join(work, 'procedural.sca');
  run(bin.splatcast, ['make-demo', '-o', files.procedural]);
  files.small = path.join(work, 'small.sca');
  run(bin.splatcast, ['make-demo', '-o', files.small, '--gaussians', '30000', '--nodes', '2000', '--kept', '3000', '--seed', '9']);
  for (const encoding of ['f16', 'packed']) {
    const dir = path.join(work, `room-${encoding}`);
    fs.rmSync(dir, { recursive: true, force: true });
    fs.mkdirSync(dir);
    for (const [name, file] of Object.entries(files)) {
      if (encoding === 'f16') fs.copyFileSync(file, path.join(dir, `${name}.sca`));
      else run(bin.splatcast, ['pack', file, path.join(dir, `${name}.sca`)]);
    }
    sources.push({ model: 'room of 4', encoding, dir, names: Object.keys(files) });
    if (encoding === 'packed') sources.push({ model: 'room of 4', encoding: 'progressive', dir, names: Object.keys(files) });
  }
}
for (const m of room ? [] : models) {
  const f16 = path.join(work, `${m}.sca`);
  if (m === 'trained') fs.copyFileSync(path.join(root, 'assets/demo-avatar.sca'), f16);
  else if (m === 'procedural') run(bin.splatcast, ['make-demo', '-o', f16]);
  else throw new Error(`--models: trained or procedural, not '${m}'`);
  const packed = path.join(work, `${m}-packed.sca`);
  run(bin.splatcast, ['pack', f16, packed]);
  sources.push({ model: m, encoding: 'f16', file: f16 }, { model: m, encoding: 'packed', file: packed },
    { model: m, encoding: 'progressive', file: packed });
}

const browser = await launchBrowser();
const rows = [];
for (const src of sources) {
  let avatars = src.dir;
  const args = ['--demo-room', 'demo', '--demo-motion', 'walk'];
  if (src.dir) {
    args.push('--demo-avatars', src.names.join(','));
  } else {
    avatars = path.join(work, `avatars-${src.model}-${src.encoding}`);
    fs.rmSync(avatars, { recursive: true, force: true });
    fs.mkdirSync(avatars);
    fs.copyFileSync(src.file, path.join(avatars, 'demo.sca'));
  }
  const server = await startServer({ avatars, args, logFile: path.join(work, 'server.log') });
  const mb = fs.readdirSync(avatars).reduce((sum, f) => sum + fs.statSync(path.join(avatars, f)).size, 0) / 1e6;
  try {
    for (const device of devices) {
      for (const net of [null, ...networks]) {
        const times = [], steps = [], roomTimes = [], fullTimes = [];
        for (let r = 0; r < runs; r++) {
          const context = await browser.newContext(DEVICES[device]);
          const page = await context.newPage();
          const cdp = await context.newCDPSession(page);
          await cdp.send('Network.enable');
          if (net) {
            await cdp.send('Network.emulateNetworkConditions', { offline: false, latency: net.rtt,
              downloadThroughput: (net.mbit * 1e6) / 8, uploadThroughput: (net.mbit * 1e6) / 8 });
          }
          await page.goto(`${server.url}/?room=demo&identity=join-${r}${src.encoding === 'progressive' ? '' : '&progressive=0'}`);
          const handle = await page.waitForFunction(() => window.splatcast?.stats?.().firstAvatarFrameMs || 0, null,
            { timeout: 180000, polling: 50 });
          const ms = await handle.jsonValue();
          times.push(ms / 1000);
          if (room) {
            const all = await page.waitForFunction(() => {
              const s = window.splatcast.stats();
              return s.avatars >= 4 && s.roomFrameMs > 0 && s.roomFrameMs >= s.lastAvatarAddedMs ? s.roomFrameMs : 0;
            }, null, { timeout: 300000, polling: 50 });
            roomTimes.push((await all.jsonValue()) / 1000);
          }
          const full = await page.waitForFunction((want) => {
            const s = window.splatcast.stats();
            return s.avatars >= want && s.previewing === 0 && s.fullQualityMs > 0 ? s.fullQualityMs : 0;
          }, room ? 4 : 1, { timeout: 300000, polling: 50 });
          fullTimes.push((await full.jsonValue()) / 1000);
          const slug = src.model.replace(/ /g, '-');
          if (r === 0) await page.screenshot({ path: path.join(work, `${slug}-${src.encoding}-${device}-${net ? `${net.mbit}mbit` : 'local'}.png`) });
          steps.push(await page.evaluate(() => {
            const at = (prefix) => performance.getEntriesByType('mark').find((m) => m.name.startsWith(prefix))?.startTime ?? NaN;
            const fetch = performance.getEntriesByType('resource').find((e) => e.name.includes('/v1/models/'));
            return { page: performance.getEntriesByType('navigation')[0].domContentLoadedEventEnd, downloaded: fetch?.responseEnd ?? NaN,
              verified: at('model-verified'), read: at('model-read'), added: at('avatar-added'), first: window.splatcast.stats().firstAvatarFrameMs };
          }));

          await context.close();
        }
        const step = Object.fromEntries(Object.keys(steps[0]).map((k) => [k, median(steps.map((x) => x[k])) / 1000]));
        const row = { ...src, mb, device, network: net ? `${net.mbit} Mbit/s, ${net.rtt} ms` : 'unthrottled', seconds: median(times), times, step,
          all: median(roomTimes), full: median(fullTimes) };
        log(JSON.stringify(row));
        rows.push(row);
      }
    }
  } finally {
    await server.stop();
  }
}
await browser.close();

console.log('\nTime to the first frame with the avatar, from opening the room link (median of', runs, 'runs, fresh cache each)\n');
console.log('| avatar | encoding | MB | device | network | first frame s | network share s | full quality s |');
console.log('|---|---|---:|---|---|---:|---:|---:|');
for (const r of rows) {
  const base = rows.find((x) => x.model === r.model && x.encoding === r.encoding && x.device === r.device && x.network === 'unthrottled');
  const share = r.network === 'unthrottled' ? '-' : (r.seconds - base.seconds).toFixed(2);
  console.log(`| ${r.model} | ${r.encoding}${r.encoding === 'f16' ? ' (baseline)' : ''} | ${r.mb.toFixed(2)} | ${r.device} | ${r.network} | ${r.seconds.toFixed(2)} | ${share} | ${r.full.toFixed(2)} |`);
}
if (room) {
  console.log('\nThe room of four: the first frame with all four avatars (s), and the network share of it\n');
  console.log('| encoding | MB | network | all four s | network share s | all four complete s |');
  console.log('|---|---:|---|---:|---:|---:|');
  for (const r of rows) {
    const base = rows.find((x) => x.encoding === r.encoding && x.device === r.device && x.network === 'unthrottled');
    console.log(`| ${r.encoding} | ${r.mb.toFixed(2)} | ${r.network} | ${r.all.toFixed(2)} | ${r.network === 'unthrottled' ? '-' : (r.all - base.all).toFixed(2)} | ${r.full.toFixed(2)} |`);
  }
}
console.log('\nTarget (issue 26): the network share at 10 Mbit/s <= 1.5 s for the trained demo.');
console.log('\nWhere the unthrottled first frame goes (seconds from opening the link, medians)\n');
console.log('| avatar | encoding | device | page loaded | model downloaded | verified | read (expanded) | avatar added | first frame |');
console.log('|---|---|---|---:|---:|---:|---:|---:|---:|');
for (const r of rows.filter((x) => x.network === 'unthrottled')) {
  const s = r.step;
  console.log(`| ${r.model} | ${r.encoding} | ${r.device} | ${[s.page, s.downloaded, s.verified, s.read, s.added, s.first].map((v) => v.toFixed(2)).join(' | ')} |`);
}
