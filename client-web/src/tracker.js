// The camera drives the avatar: MediaPipe Pose (its wasm, graph and models copied from the npm
// package into vendor/mediapipe-pose/ and served by splatcast-server — nothing from a CDN) finds
// the person's 33 body landmarks in each camera frame on this device, the landmark solver
// (landmarks.js, the twin of mocap/landmarks.h) turns them into the 79 pose parameters, and only
// those leave the device. MediaPipe Face Mesh (vendor/mediapipe-face/) reads the face on a crop
// around the head the body tracker found; face.js turns it into the 10 expression parameters.
// Events: 'pose' { pose, captureUs, confidence }, 'status' { fps, ms, model, confidence, person,
// face }, 'problem' { message } (tracking stopped), 'warning' { message } (the face tracker failed;
// the body goes on).
import { LandmarkSolver, OneEuroFilter, POSE_LANDMARKS } from './landmarks.js';
import { FaceSolver, F, headCrop } from './face.js';

const ASSETS = 'vendor/mediapipe-pose/';
const FACE_ASSETS = 'vendor/mediapipe-face/';
const FACE_CROP = 256;  // the head crop handed to Face Mesh, in pixels
// The face points drawn over the preview: eyes, brows, lips.
const FACE_DOTS = [F.rightEyeOuter, F.rightEyeInner, ...F.rightLidUpper, ...F.rightLidLower, F.leftEyeOuter, F.leftEyeInner,
  ...F.leftLidUpper, ...F.leftLidLower, ...F.rightBrow, ...F.leftBrow, F.lipUpperInner, F.lipLowerInner, F.mouthLeft, F.mouthRight,
  0, 17, 37, 267, 84, 314];
// The skeleton drawn over the preview (MediaPipe landmark indices).
const BONES = [[11, 12], [11, 13], [13, 15], [12, 14], [14, 16], [11, 23], [12, 24], [23, 24], [23, 25], [25, 27], [24, 26], [26, 28],
  [27, 29], [29, 31], [27, 31], [28, 30], [30, 32], [28, 32], [15, 19], [15, 17], [17, 19], [16, 20], [16, 18], [18, 20], [0, 7], [0, 8]];

export class TrackerError extends Error {}

const mean = (xs) => (xs.length ? xs.reduce((a, b) => a + b, 0) / xs.length : 0);

const scriptsLoading = new Map();
function loadScript(src, global, what) {
  if (globalThis[global]) return Promise.resolve();
  if (!scriptsLoading.has(src)) {
    scriptsLoading.set(src, new Promise((resolve, reject) => {
      const s = document.createElement('script');
      s.src = src;
      s.onload = () => (globalThis[global] ? resolve() : reject(new TrackerError(`the ${what} did not load (${src} defines no ${global})`)));
      s.onerror = () => reject(new TrackerError(`the ${what} could not be loaded from ${src} (is MediaPipe installed on the server? deploy/install-deps.sh copies it)`));
      document.head.appendChild(s);
    }));
  }
  return scriptsLoading.get(src);
}

// MediaPipe's world landmarks (metres, origin between the hips, x to the image's right, y down,
// z away from the camera) in our frame (+Y up; a person facing the camera faces +Z).
export function toOurFrame(world) {
  const out = new Array(POSE_LANDMARKS);
  for (let i = 0; i < POSE_LANDMARKS; i++) {
    const l = world?.[i];
    out[i] = l ? { x: l.x, y: -l.y, z: -l.z, visibility: l.visibility ?? 0 } : { x: NaN, y: NaN, z: NaN, visibility: 0 };
  }
  return out;
}

// Where the person stands, from the picture: the world landmarks are centred on the hips, so the
// root comes from the image. A pinhole camera with a vertical field of view of FOV_DEG (a
// webcam's; the page cannot know the lens): the torso's length in metres over its length in
// pixels gives the distance, the hips' offset from the image centre the sideways position.
const FOV_DEG = 50;
export function rootFromImage(image, world, width, height) {
  const ok = (l) => l && Number.isFinite(l.x) && Number.isFinite(l.y) && (l.visibility ?? 1) >= 0.5;
  if (!image || !world || ![11, 12, 23, 24].every((i) => ok(image[i]) && ok(world[i]))) return null;
  const mid = (a, b, w, h) => [((a.x + b.x) / 2) * w, ((a.y + b.y) / 2) * h, ((a.z + b.z) / 2)];
  const sImg = mid(image[11], image[12], width, height), hImg = mid(image[23], image[24], width, height);
  const sW = mid(world[11], world[12], 1, 1), hW = mid(world[23], world[24], 1, 1);
  const pixels = Math.hypot(sImg[0] - hImg[0], sImg[1] - hImg[1]);
  const metres = Math.hypot(sW[0] - hW[0], sW[1] - hW[1], sW[2] - hW[2]);
  if (!(pixels > 4) || !(metres > 0.1)) return null;
  const focal = (height / 2) / Math.tan((FOV_DEG * Math.PI / 180) / 2);
  const distance = focal * metres / pixels;
  return { x: (hImg[0] - width / 2) * distance / focal, distance };
}

export class CameraTracker extends EventTarget {
  // jointRest: the published avatar's rest joints; video: the preview element; overlay: a canvas
  // over it for the skeleton. maxRate: frames per second at most; model: 'auto', 'lite' or 'full'.
  // face: read the expression from the face (Face Mesh) too.
  constructor({ jointRest, video, overlay, maxRate = 30, model = 'auto', face = true }) {
    super();
    Object.assign(this, { video, overlay, maxRate, modelChoice: model, faceWanted: face });
    this.solver = new LandmarkSolver(jointRest, { translate: false });
    this.running = false;
    // 'auto' starts with the full model (it reads foreshortened limbs far better: bench-camera-motion)
    // and drops to lite on a device where it cannot keep ~8 frames a second.
    this.model = model === 'lite' ? 'lite' : 'full';
    this.times = [];             // body tracking ms of the last frames
    this.starts = [];            // when the last frames began (the rate, face included)
    this.frames = 0;
    this.holdOnTheSpot = false;  // a toggle: the avatar turns and bends but stays where it is
    this.rootFilters = [new OneEuroFilter(0.5, 1.0, 1.0), new OneEuroFilter(0.5, 1.0, 1.0)];
    this.rootOrigin = null;      // the first frame's position: the avatar starts where it stands
    this.faceSolver = new FaceSolver();
    this.expression = new Array(10).fill(0);
    this.faceEvery = 1;          // the face is read every this many frames (2 on a slow device)
    this.faceTimes = [];
  }

  async start() {
    if (!navigator.mediaDevices?.getUserMedia) throw new TrackerError('this browser gives the page no camera (navigator.mediaDevices is missing; the page needs https or localhost)');
    try {
      this.stream = await navigator.mediaDevices.getUserMedia({ video: { facingMode: 'user', width: { ideal: 640 }, height: { ideal: 480 } }, audio: false });
    } catch (e) {
      if (e.name === 'NotAllowedError') throw new TrackerError('the camera was denied: allow it for this page to drive your avatar');
      if (e.name === 'NotFoundError' || e.name === 'OverconstrainedError') throw new TrackerError('no camera was found on this device');
      throw new TrackerError(`the camera could not be opened: ${e.message}`);
    }
    this.video.srcObject = this.stream;
    this.video.muted = true;
    this.video.playsInline = true;
    await this.video.play();
    await loadScript(`${ASSETS}pose.js`, 'Pose', 'body tracker');
    this.pose = new globalThis.Pose({ locateFile: (file) => `${ASSETS}${file}` });
    this.configure();
    this.pose.onResults((r) => { this.results = r; });
    await this.pose.initialize();
    // Face Mesh after Pose is up, never both at once: two MediaPipe solutions loading together
    // can take each other's wasm. Without it the body still drives the avatar.
    if (this.faceWanted) {
      try {
        await loadScript(`${FACE_ASSETS}face_mesh.js`, 'FaceMesh', 'face tracker');
        this.face = new globalThis.FaceMesh({ locateFile: (file) => `${FACE_ASSETS}${file}` });
        this.face.setOptions({ maxNumFaces: 1, refineLandmarks: false, minDetectionConfidence: 0.5, minTrackingConfidence: 0.5, selfieMode: false });
        this.face.onResults((r) => { this.faceResults = r; });
        await this.face.initialize();
        this.crop = document.createElement('canvas');
        this.crop.width = this.crop.height = FACE_CROP;
      } catch (e) {
        this.face = null;
        this.faceProblem = `the face tracker failed to load (${e.message}); the body still drives the avatar, the face stays neutral`;
      }
    }
    this.running = true;
    this.loop();
  }

  configure() {
    this.pose.setOptions({ modelComplexity: this.model === 'full' ? 1 : 0, smoothLandmarks: false, enableSegmentation: false,
      minDetectionConfidence: 0.5, minTrackingConfidence: 0.5, selfieMode: false });
  }

  async loop() {
    let last = 0;
    while (this.running) {
      const began = performance.now();
      if (this.video.readyState >= 2) {
        // The frame's time is its capture time: capture-to-render latency includes tracking. The
        // frame is copied once, so that the body and the face are read from the same picture.
        const captureUs = Math.round((performance.timeOrigin + began) * 1000);
        const frame = this.grab();
        this.results = null;
        try {
          await this.pose.send({ image: frame });
        } catch (e) {
          this.dispatchEvent(new CustomEvent('problem', { detail: { message: `the body tracker failed: ${e.message}` } }));
          this.stop();
          return;
        }
        if (!this.running) return;
        const ms = performance.now() - began;
        this.times.push(ms);
        if (this.times.length > 10) this.times.shift();
        this.starts.push(began);
        if (this.starts.length > 11) this.starts.shift();
        this.adapt();
        const dt = last ? (began - last) / 1000 : 0;
        last = began;
        const world = this.results?.poseWorldLandmarks;
        const solveStart = performance.now();
        const pose = this.solver.solve(toOurFrame(world), dt);
        this.solveUs = (performance.now() - solveStart) * 1000;
        // Stepping sideways (x) and towards the camera (+z) moves the avatar.
        const at = rootFromImage(this.results?.poseLandmarks, world, this.video.videoWidth, this.video.videoHeight);
        if (at && !this.holdOnTheSpot) {
          const x = this.rootFilters[0].filter(at.x, dt), d = this.rootFilters[1].filter(at.distance, dt);
          this.rootOrigin ??= { x, d };
          this.root = [x - this.rootOrigin.x, 0, this.rootOrigin.d - d];
        }
        if (this.root && !this.holdOnTheSpot) {
          pose[0] = Math.fround(this.root[0]);
          pose[2] = Math.fround(this.root[2]);
        }
        if (this.face && this.frames % this.faceEvery === 0) {
          const faceStart = performance.now();
          await this.readFace(this.results?.poseLandmarks, this.lastFace ? (faceStart - this.lastFace) / 1000 : 0);
          if (!this.running) return;
          this.lastFace = faceStart;
          this.faceTimes.push(performance.now() - faceStart);
          if (this.faceTimes.length > 10) this.faceTimes.shift();
        } else if (!this.face) {
          this.expression = this.faceSolver.solve(null, dt);   // off or failed: neutral (eased)
        }
        for (let k = 0; k < 10; k++) pose[69 + k] = this.expression[k];
        const report = this.solver.report;
        this.frames++;
        this.draw(this.results?.poseLandmarks);
        this.dispatchEvent(new CustomEvent('pose', { detail: { pose, captureUs, confidence: report.confidence, person: report.bodyFound } }));
        this.dispatchEvent(new CustomEvent('status', { detail: this.status(report) }));
      }
      const wait = Math.max(0, 1000 / this.maxRate - (performance.now() - began));
      await new Promise((r) => setTimeout(r, wait));
    }
  }

  // The camera's current picture, copied into this.frame (a canvas of the video's size).
  grab() {
    const w = this.video.videoWidth, h = this.video.videoHeight;
    this.frame ??= document.createElement('canvas');
    if (this.frame.width !== w || this.frame.height !== h) { this.frame.width = w; this.frame.height = h; }
    this.frame.getContext('2d', { willReadFrequently: false }).drawImage(this.video, 0, 0, w, h);
    return this.frame;
  }

  // The face of this frame: Face Mesh on the head's crop (the body tracker's head landmarks say
  // where, else the centred square).
  async readFace(image, dt) {
    const w = this.video.videoWidth, h = this.video.videoHeight;
    const box = headCrop(image, w, h);
    this.faceBox = box;
    const g = this.crop.getContext('2d');
    g.fillStyle = '#000';
    g.fillRect(0, 0, FACE_CROP, FACE_CROP);
    g.drawImage(this.frame, box.x, box.y, box.size, box.size, 0, 0, FACE_CROP, FACE_CROP);
    this.faceResults = null;
    try {
      await this.face.send({ image: this.crop });
    } catch (e) {
      // The body goes on; the face eases to neutral.
      this.face = null;
      this.faceProblem = `the face tracker failed (${e.message}); the body still drives the avatar, the face stays neutral`;
      this.dispatchEvent(new CustomEvent('warning', { detail: { message: this.faceProblem } }));
    }
    const landmarks = this.faceResults?.multiFaceLandmarks?.[0] ?? null;
    this.faceLandmarks = landmarks;
    this.expression = this.faceSolver.solve(landmarks, dt);
  }

  // Weak devices: a tracker slower than ~8 frames a second with the full model takes the lite one,
  // and one slower than 4 a second reads the face every other frame; the rate is whatever the
  // device gives (one frame tracked at a time, never queued).
  // The first frame of a model compiles its shaders and is not counted; a second frame of the full
  // model over 250 ms is enough to know it will not do.
  adapt() {
    const settled = this.times.slice(1);
    if (this.modelChoice === 'auto' && this.model === 'full' && settled.length >= 1 && settled.at(-1) > 250) {
      this.switchModel('lite');
      return;
    }
    if (settled.length < 4) return;
    const ms = mean(settled);
    if (this.face) this.faceEvery = ms > 250 ? 2 : 1;
    if (this.modelChoice !== 'auto') return;
    if (ms > 120 && this.model !== 'lite') this.switchModel('lite');
  }

  switchModel(model) {
    this.model = model;
    this.configure();
    this.times = [];
  }

  status(report) {
    const ms = mean(this.times);
    const n = this.starts.length;
    const fps = n >= 2 ? (n - 1) * 1000 / (this.starts[n - 1] - this.starts[0]) : ms ? Math.min(this.maxRate, 1000 / ms) : 0;
    return { fps, ms, model: this.model, confidence: report.confidence,
      person: report.bodyFound, frames: this.frames, solveUs: this.solveUs,
      face: this.face ? { found: this.faceSolver.found, every: this.faceEvery, ms: mean(this.faceTimes), values: { ...this.faceSolver.values } } : null,
      faceProblem: this.faceProblem ?? null };
  }

  draw(landmarks) {
    const c = this.overlay;
    if (!c) return;
    const w = this.video.videoWidth || 320, h = this.video.videoHeight || 240;
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
    const g = c.getContext('2d');
    g.clearRect(0, 0, w, h);
    if (!landmarks) return;
    g.lineWidth = Math.max(2, w / 160);
    g.strokeStyle = '#4cf58b';
    for (const [a, b] of BONES) {
      const p = landmarks[a], q = landmarks[b];
      if (!p || !q || (p.visibility ?? 1) < 0.5 || (q.visibility ?? 1) < 0.5) continue;
      g.beginPath();
      g.moveTo(p.x * w, p.y * h);
      g.lineTo(q.x * w, q.y * h);
      g.stroke();
    }
    g.fillStyle = '#ffd24c';
    for (const p of landmarks) {
      if ((p.visibility ?? 1) < 0.5) continue;
      g.fillRect(p.x * w - 2, p.y * h - 2, 4, 4);
    }
    const box = this.faceBox, face = this.faceLandmarks;
    if (box && face) {
      g.fillStyle = '#ff7ad9';
      const d = Math.max(1.5, w / 400);
      for (const i of FACE_DOTS) g.fillRect(box.x + face[i].x * box.size - d / 2, box.y + face[i].y * box.size - d / 2, d, d);
    }
  }

  stop() {
    this.running = false;
    for (const t of this.stream?.getTracks() ?? []) t.stop();
    this.stream = null;
    if (this.video) this.video.srcObject = null;
    this.pose?.close?.();
    this.pose = null;
    this.face?.close?.();
    this.face = null;
  }
}
