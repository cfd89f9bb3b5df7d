// The page in a room of a running server, screenshotted: what a person opening the room link sees
// (headless Chromium, WebGPU on SwiftShader here). Waits until N avatars are drawn, then a few
// seconds of motion, and writes the page's PNG.
//   node scripts/screenshot-room.mjs [--url http://127.0.0.1:8080/?room=demo] [--avatars 2]
//        [--wait 4] [--width 1280 --height 720] -o docs/images/demo-room.png
// (`make run` in another shell serves the demo room: the synthetic and the real avatar.)
import fs from 'node:fs';
import { launchBrowser, waitFor } from '../tests/web/harness.mjs';

const args = process.argv.slice(2);
const opt = (name, fallback) => {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : fallback;
};
if (args.includes('--help')) {
  console.log('usage: node scripts/screenshot-room.mjs [--url URL] [--avatars N] [--wait SECONDS] [--width W --height H] -o FILE.png');
  process.exit(0);
}
const out = opt('-o', null);
if (!out) {
  console.error('screenshot-room: -o FILE.png is needed (--help)');
  process.exit(2);
}
const url = opt('--url', 'http://127.0.0.1:8080/?room=demo');
const want = Number(opt('--avatars', '1'));
const waitS = Number(opt('--wait', '4'));
const width = Number(opt('--width', '1280')), height = Number(opt('--height', '720'));

const browser = await launchBrowser();
try {
  const page = await browser.newPage({ viewport: { width, height } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.goto(url);
  const ready = await page.evaluate(() => window.splatcast.ready);
  if (!ready.ok) throw new Error(`page not ready: ${ready.error}`);
  await waitFor(page, (n) => window.splatcast.stats().avatars >= n, want, { timeout: 180000, what: `${want} avatar(s) on the page` });
  await new Promise((r) => setTimeout(r, 1000 * waitS));
  await page.screenshot({ path: out });
  const s = await page.evaluate(() => window.splatcast.stats());
  console.log(`screenshot-room: ${out}: ${s.avatars} avatar(s), ${s.participants} participant(s), ${Number(s.fps).toFixed(1)} fps`);
  if (errors.length) {
    console.error(`screenshot-room: the page reported errors:\n  ${errors.join('\n  ')}`);
    process.exitCode = 1;
  }
  fs.statSync(out);
} finally {
  await browser.close();
}
