import { chromium } from 'playwright-core';
import fs from 'node:fs';
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true,
  args: ['--no-sandbox','--enable-unsafe-webgpu','--use-angle=swiftshader','--enable-unsafe-swiftshader','--ignore-gpu-blocklist','--enable-gpu','--enable-features=Vulkan','--use-vulkan=swiftshader','--disable-background-networking','--disable-component-update','--disable-sync','--no-first-run','--disable-quic'] });
const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
page.on('console', m => console.log('console:', m.type(), m.text().slice(0, 800)));
await page.goto('http://127.0.0.1:18080/?room=demo');
console.log(await page.evaluate(() => window.splatcast.ready));
const r = await page.evaluate(async () => {
  const s = window.splatcast;
  const id = s.avatars()[0].contentId;
  const cam = await s.defaultCamera(id);
  const out = await s.renderFixed({ contentId: id, pose: new Array(79).fill(0), camera: cam });
  return { out, cam, stats: s.stats() };
});
console.log(JSON.stringify(r).slice(0, 1500));
fs.writeFileSync('/tmp/wt/cam.json', JSON.stringify({ ...r.cam, world_to_camera: r.cam.worldToCamera }));
const box = await page.locator('#canvas').boundingBox();
console.log(JSON.stringify(box));
await page.screenshot({ path: '/tmp/wt/canvas.png', clip: { x: Math.round(box.x), y: Math.round(box.y), width: 512, height: 512 } });
await page.screenshot({ path: '/tmp/wt/page.png' });
await browser.close();
