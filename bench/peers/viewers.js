// The three peer web splat viewers behind one interface, for bench/bench_web.mjs:
//   load({ width, height, fovY, eye, target, near, far, plyUrl }) → { splats, loadMs }
//   frame() → renders once and returns after the GPU has finished it (gl.finish + a 1-pixel read,
//             both round trips to Chromium's GPU process); the sort each peer runs on a worker is
//             settled at load and does not re-run at a fixed camera
//   covered() → the fraction of canvas pixels that differ from the corner pixel (a blank canvas is
//               not a timing)
// The camera is the one Splatcast's scene mode uses (OpenCV axes, +Y up), given by eye and target.

const pause = (ms) => new Promise((r) => setTimeout(r, ms));

function canvasOf(width, height) {
  const c = document.createElement('canvas');
  c.id = 'canvas';
  Object.assign(c, { width, height });
  c.style.cssText = `display:block;width:${width}px;height:${height}px`;
  document.body.append(c);
  return c;
}

// Waits on every GL command so far: Chromium's gl.finish() returns before the GPU process is done;
// reading a pixel of the default framebuffer does not.
function finish(gl) {
  gl.finish();
  gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
}

function coverage(gl) {
  const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
  const px = new Uint8Array(4 * w * h);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
  let n = 0;
  for (let i = 0; i < px.length; i += 4) {
    if (Math.abs(px[i] - px[0]) + Math.abs(px[i + 1] - px[1]) + Math.abs(px[i + 2] - px[2]) > 48) n++;
  }
  return n / (w * h);
}

// Loops render + finish until `ready()` holds for a few frames in a row (their sorts are async).
async function settle(render, gl, ready, limit = 3000) {
  for (let i = 0, streak = 0; i < limit && streak < 3; i++) {
    render();
    finish(gl);
    streak = ready() ? streak + 1 : 0;
    await pause(10);
  }
}

async function threeCamera(THREE, cfg) {
  const camera = new THREE.PerspectiveCamera(cfg.fovY, cfg.width / cfg.height, cfg.near, cfg.far);
  camera.position.set(...cfg.eye);
  camera.up.set(0, 1, 0);
  camera.lookAt(new THREE.Vector3(...cfg.target));
  camera.updateMatrixWorld();
  return camera;
}

const VIEWERS = {
  // GaussianSplats3D driven by hand (not self-driven): update() then render() per frame.
  async mkkellogg() {
    const THREE = await import('three');
    const GS = await import('@mkkellogg/gaussian-splats-3d');
    let gl, render, v;
    return {
      async load(cfg) {
        const renderer = new THREE.WebGLRenderer({ canvas: canvasOf(cfg.width, cfg.height), antialias: false });
        renderer.setPixelRatio(1);
        renderer.setSize(cfg.width, cfg.height);
        gl = renderer.getContext();
        const camera = await threeCamera(THREE, cfg);
        v = new GS.Viewer({ selfDrivenMode: false, renderer, camera, useBuiltInControls: false, sharedMemoryForWorkers: false,
          gpuAcceleratedSort: false, ignoreDevicePixelRatio: true, sceneRevealMode: GS.SceneRevealMode.Instant,
          sphericalHarmonicsDegree: 0, logLevel: GS.LogLevel.None });
        const t0 = performance.now();
        await v.addSplatScene(cfg.plyUrl, { showLoadingUI: false, progressiveLoad: false, format: GS.SceneFormat.Ply });
        render = () => { v.update(); v.render(); };
        await settle(render, gl, () => v.splatRenderReady && !v.sortRunning && v.splatRenderCount > 0);
        return { splats: v.splatMesh.getSplatCount(), loadMs: performance.now() - t0 };
      },
      frame() { render(); finish(gl); },
      covered() { render(); return coverage(gl); },
    };
  },
  // gsplat.js: its WebGLRenderer and camera (intrinsics set from the vertical field of view).
  async gsplatjs() {
    const SPLAT = await import('gsplat');
    let gl, render;
    return {
      async load(cfg) {
        const renderer = new SPLAT.WebGLRenderer(canvasOf(cfg.width, cfg.height), []);
        renderer.setSize(cfg.width, cfg.height);
        gl = renderer.gl;
        const camera = new SPLAT.Camera();
        camera.data.fx = camera.data.fy = 0.5 * cfg.height / Math.tan(0.5 * cfg.fovY * Math.PI / 180);
        camera.data.near = cfg.near;
        camera.data.far = cfg.far;
        // Camera-to-world rotation with columns right, down, forward (OpenCV axes).
        const sub = (a, b) => a.map((x, i) => x - b[i]);
        const unit = (a) => { const l = Math.hypot(...a); return a.map((x) => x / l); };
        const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        const fwd = unit(sub(cfg.target, cfg.eye));
        const right = unit(cross(fwd, [0, 1, 0]));
        const down = cross(fwd, right);
        camera.position = new SPLAT.Vector3(...cfg.eye);
        camera.rotation = SPLAT.Quaternion.FromMatrix3(new SPLAT.Matrix3(right[0], down[0], fwd[0], right[1], down[1], fwd[1],
          right[2], down[2], fwd[2]));
        const scene = new SPLAT.Scene();
        const t0 = performance.now();
        const splat = await SPLAT.PLYLoader.LoadAsync(cfg.plyUrl, scene, () => {});
        const n = splat.data.vertexCount;
        render = () => renderer.render(scene, camera);
        await settle(render, gl, () => renderer.renderProgram.depthIndex.length === n);
        return { splats: n, loadMs: performance.now() - t0 };
      },
      frame() { render(); finish(gl); },
      covered() { render(); return coverage(gl); },
    };
  },
  // Spark: a SparkRenderer and one SplatMesh in a three.js scene.
  async spark() {
    const THREE = await import('three');
    const { SparkRenderer, SplatMesh } = await import('@sparkjsdev/spark');
    let gl, render;
    return {
      async load(cfg) {
        const renderer = new THREE.WebGLRenderer({ canvas: canvasOf(cfg.width, cfg.height), antialias: false });
        renderer.setPixelRatio(1);
        renderer.setSize(cfg.width, cfg.height);
        gl = renderer.getContext();
        const camera = await threeCamera(THREE, cfg);
        const scene = new THREE.Scene();
        const spark = new SparkRenderer({ renderer });
        scene.add(spark);
        const t0 = performance.now();
        const mesh = new SplatMesh({ url: cfg.plyUrl });
        scene.add(mesh);
        await mesh.initialized;
        render = () => renderer.render(scene, camera);
        await settle(render, gl, () => !spark.sorting && !spark.sortDirty && spark.activeSplats > 0);
        return { splats: spark.activeSplats, loadMs: performance.now() - t0 };
      },
      frame() { render(); finish(gl); },
      covered() { render(); return coverage(gl); },
    };
  },
};

export const PEERS = Object.keys(VIEWERS);

export function viewer(name) {
  if (!VIEWERS[name]) return Promise.reject(new Error(`no peer viewer '${name}' (${PEERS.join(', ')})`));
  return VIEWERS[name]();
}
