// Shared by the browser client's tests and benchmark: the build's programs, a real
// splatcast-server process, Debian's Chromium driven by playwright-core, PNG comparison.
import { execFileSync, spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { PNG } from 'pngjs';

export const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const build = process.env.SPLATCAST_BUILD || path.join(root, 'build/release');
export const sharedData = process.env.SPLATCAST_SHARED_DATA || path.join(root, '../shared/data');
export const bin = {
  splatcast: path.join(build, 'bin/splatcast'),
  server: path.join(build, 'bin/splatcast-server'),
};
export const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';

export function workDir(name) {
  const dir = path.join(process.env.SPLATCAST_WEB_WORK || path.join(build, 'web-tests'), name);
  fs.rmSync(dir, { recursive: true, force: true });
  fs.mkdirSync(dir, { recursive: true });
  return dir;
}

export function run(program, args) {
  return execFileSync(program, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Starts splatcast-server; resolves once its HTTP port answers /readyz.
export async function startServer({ avatars, httpPort = 0, args = [], logFile }) {
  const portFile = path.join(path.dirname(logFile), `port-${Date.now()}.json`);
  const log = fs.openSync(logFile, 'a');
  const proc = spawn(bin.server, ['--avatars', avatars, '--http-port', String(httpPort), '--grpc-port', '0', '--web-root',
    path.join(root, 'client-web'), '--port-file', portFile, ...args], { stdio: ['ignore', log, log] });
  const exited = new Promise((r) => proc.once('exit', (code, signal) => r({ code, signal })));
  let port = 0;
  for (let i = 0; i < 200 && !port; i++) {
    if (proc.exitCode !== null) throw new Error(`splatcast-server exited early (${proc.exitCode}); see ${logFile}`);
    try {
      port = JSON.parse(fs.readFileSync(portFile, 'utf8')).http_port;
    } catch {
      await sleep(50);
    }
  }
  if (!port) throw new Error(`splatcast-server wrote no port file; see ${logFile}`);
  for (let i = 0; i < 100; i++) {
    try {
      if ((await fetch(`http://127.0.0.1:${port}/readyz`)).ok) break;
    } catch { /* not yet */ }
    await sleep(50);
  }
  return {
    port, proc, url: `http://127.0.0.1:${port}`,
    async stop() {
      if (proc.exitCode === null) proc.kill('SIGTERM');
      return exited;
    },
    async metric(name) {
      const text = await (await fetch(`http://127.0.0.1:${port}/metrics`)).text();
      const line = text.split('\n').find((l) => l.startsWith(`${name} `) || l.startsWith(`${name}{`));
      return line ? Number(line.split(' ').pop()) : NaN;
    },
  };
}

// Chromium with WebGPU on SwiftShader, headless. The canvas needs Vulkan compositing (else the
// WebGPU swap chain has no shared-image backing and the device is lost on the first present);
// the background-networking flags keep Chromium off this machine's closed network.
export const chromiumArgs = ['--no-sandbox', '--enable-unsafe-webgpu', '--enable-unsafe-swiftshader', '--use-angle=swiftshader',
  '--ignore-gpu-blocklist', '--enable-gpu', '--enable-features=Vulkan', '--use-vulkan=swiftshader', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic', '--disable-default-apps'];

export function launchBrowser() {
  if (!fs.existsSync(chromiumPath)) throw new Error(`Chromium is not installed at ${chromiumPath} (deploy/install-deps.sh installs Debian's chromium)`);
  return chromium.launch({ executablePath: chromiumPath, headless: true, args: chromiumArgs });
}

// A page with its console and errors collected (printed when a test fails).
export async function openPage(context, url, logs = []) {
  const page = await context.newPage({ viewport: { width: 1400, height: 900 } });
  page.on('console', (m) => logs.push(`[console.${m.type()}] ${m.text()}`));
  page.on('pageerror', (e) => logs.push(`[pageerror] ${e.message}`));
  await page.goto(url);
  const ready = await page.evaluate(() => window.splatcast.ready);
  if (!ready.ok) throw new Error(`page not ready: ${ready.error}`);
  return page;
}

export async function waitFor(page, fn, arg, { timeout = 60000, what = 'condition' } = {}) {
  try {
    await page.waitForFunction(fn, arg, { timeout, polling: 200 });
  } catch (e) {
    const stats = await page.evaluate(() => window.splatcast.stats()).catch(() => ({}));
    throw new Error(`timed out waiting for ${what}; page stats: ${JSON.stringify(stats)}`);
  }
}

export function readPng(file) {
  return PNG.sync.read(fs.readFileSync(file));
}

// PSNR (dB) over the RGB channels of two same-sized images.
export function psnr(a, b) {
  if (a.width !== b.width || a.height !== b.height) throw new Error(`sizes differ: ${a.width}x${a.height} vs ${b.width}x${b.height}`);
  let se = 0;
  for (let i = 0; i < a.width * a.height; i++) {
    for (let c = 0; c < 3; c++) {
      const d = a.data[4 * i + c] - b.data[4 * i + c];
      se += d * d;
    }
  }
  const mse = se / (3 * a.width * a.height);
  return mse === 0 ? Infinity : 10 * Math.log10(255 * 255 / mse);
}

// Frames of a .spt pose track (core/src/pose_track.cpp): 79 values each, f16 where the wire is.
export function readPoseTrack(file, halfToFloat) {
  const b = fs.readFileSync(file);
  if (b.subarray(0, 8).toString('latin1') !== 'SPLATPTK') throw new Error(`${file}: not a pose track`);
  const frames = b.readUInt32LE(16);
  const out = [];
  for (let f = 0; f < frames; f++) {
    const o = 24 + f * (8 + 12 + 152);
    const p = new Float64Array(79);
    for (let i = 0; i < 3; i++) p[i] = b.readFloatLE(o + 8 + 4 * i);
    for (let i = 0; i < 76; i++) p[3 + i] = halfToFloat(b.readUInt16LE(o + 20 + 2 * i));
    out.push(p);
  }
  return { fps: b.readFloatLE(20), frames: out };
}

// PNG pictures as a Y4M video (4:2:0, what Chromium's fake camera plays): `input` one file or a
// list of them, each shown for `frames` frames at 10 fps.
export function pngToY4m(input, y4mFile, frames) {
  const files = Array.isArray(input) ? input : [input];
  let header = null;
  const parts = [];
  for (const file of files) {
    const { width: w, height: h, data } = PNG.sync.read(fs.readFileSync(file));
    header ??= Buffer.from(`YUV4MPEG2 W${w} H${h} F10:1 Ip A1:1 C420jpeg\n`);
    const Y = Buffer.alloc(w * h), U = Buffer.alloc((w / 2) * (h / 2)), V = Buffer.alloc((w / 2) * (h / 2));
    for (let y = 0; y < h; y++) {
      for (let x = 0; x < w; x++) {
        const i = 4 * (y * w + x);
        Y[y * w + x] = Math.round(0.299 * data[i] + 0.587 * data[i + 1] + 0.114 * data[i + 2]);
      }
    }
    for (let y = 0; y < h / 2; y++) {
      for (let x = 0; x < w / 2; x++) {
        let r = 0, g = 0, b = 0;
        for (const [dx, dy] of [[0, 0], [1, 0], [0, 1], [1, 1]]) {
          const i = 4 * ((2 * y + dy) * w + 2 * x + dx);
          r += data[i] / 4; g += data[i + 1] / 4; b += data[i + 2] / 4;
        }
        U[y * (w / 2) + x] = Math.round(128 - 0.168736 * r - 0.331264 * g + 0.5 * b);
        V[y * (w / 2) + x] = Math.round(128 + 0.5 * r - 0.418688 * g - 0.081312 * b);
      }
    }
    for (let f = 0; f < frames; f++) parts.push(Buffer.from('FRAME\n'), Y, U, V);
  }
  fs.writeFileSync(y4mFile, Buffer.concat([header, ...parts]));
}

// A PNG shifted `dx` pixels to the right, the uncovered strip white.
export function shiftPng(inFile, outFile, dx) {
  const src = PNG.sync.read(fs.readFileSync(inFile));
  const out = new PNG({ width: src.width, height: src.height });
  out.data.fill(255);
  for (let y = 0; y < src.height; y++) {
    for (let x = 0; x < src.width; x++) {
      const sx = x - dx;
      if (sx < 0 || sx >= src.width) continue;
      src.data.copy(out.data, 4 * (y * src.width + x), 4 * (y * src.width + sx), 4 * (y * src.width + sx) + 4);
    }
  }
  fs.writeFileSync(outFile, PNG.sync.write(out));
}
