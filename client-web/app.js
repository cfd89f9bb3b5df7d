// The Splatcast page: a live telepresence room (every participant's avatar decoded and splatted
// here with WebGPU from its pose stream), publishing from the browser (a built-in motion or a
// dropped BVH), and a static INRIA PLY scene mode. window.splatcast exposes state and a few hooks
// for the end-to-end tests and the benchmark.
import { OrbitController, checkCamera, orbit } from './src/camera.js';
import { parseBvh, retargetBvh } from './src/bvh.js';
import { VerifyError, fetchModel, fetchStats } from './src/fetch_model.js';
import { JitterBuffer } from './src/jitter.js';
import { defaultCamera, parseModel } from './src/model.js';
import { MAX_PRELUDE_BYTES, expandPackedModel, expandPackedPrefix, isPackedModel, packedLayout } from './src/model_pack.js';
import { MOTION_NAMES, motionPose } from './src/motion.js';
import { frameScene, parsePly } from './src/ply.js';
import { encodePose } from './src/pose.js';
import { PoseStreamDecoder } from './src/pose_coding.js';
import { Renderer, requestDevice } from './src/renderer.js';
import { Session, clientTimeUs } from './src/session.js';
import { CameraTracker } from './src/tracker.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const num = (name, def, lo, hi) => {
  const v = params.has(name) ? Number(params.get(name)) : def;
  return Number.isFinite(v) ? Math.min(hi, Math.max(lo, v)) : def;
};
const config = {
  room: params.get('room') || 'demo',
  token: params.get('token') || '',
  server: params.get('server') || `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}`,
  delayMs: num('delay', 50, 0, 2000),
  // A fixed image size when ?width/?height say so; else the canvas follows its view at
  // devicePixelRatio × the render scale, within maxPixels.
  fixedSize: params.has('width') || params.has('height'),
  width: Math.round(num('width', 960, 16, 4096)),
  height: Math.round(num('height', 540, 16, 4096)),
  scale: num('scale', 1, 0.1, 1),
  maxPixels: Math.round(num('maxpixels', 1920 * 1080, 16 * 16, 4096 * 4096)),
  identity: params.get('identity') || `web-${Math.random().toString(36).slice(2, 8)}`,
  name: params.get('name') || '',
  scene: params.get('scene') || '',
  publish: params.get('publish') || '',
  rate: num('rate', 30, 1, 120),
  poseCoding: params.get('pose') === 'f16' ? 'f16' : 'delta',   // how the server writes poses (docs/pose-coding.md)
  raster: params.get('raster') === 'tiles' ? 'tiles' : 'quads',   // quads: the raster pipeline; tiles: the exact compute path
  target: ['f16', 'f32'].includes(params.get('target')) ? params.get('target') : 'auto',   // the quads' blend target
  // A packed model's levels are shown as they arrive (docs/model-packing.md); ?progressive=0 waits for the whole file.
  progressive: params.get('progressive') !== '0',
};

const errors = [];
function showError(message) {
  errors.push(message);
  console.error(message);
  const e = $('error');
  e.textContent = errors.slice(-4).join('\n');
  e.hidden = false;
}
function setStatus(state, text) {
  const s = $('status');
  s.dataset.state = state;
  s.textContent = text;
}

// ---- state ----
const models = new Map();        // content id -> Promise<parsed model>
const participants = new Map();  // participant id -> { participant, jitter }
const byStream = new Map();      // stream id -> participant id
const latency = [];              // ms, capture → arrival (server clock)
let renderer = null;
let session = null;
let publisher = null;
let controller = null;
let frozen = false;
let sceneLoaded = false;
const counters = { rendered: 0, framesIn: 0, bytesIn: 0, at: performance.now(), fps: 0, framesPerS: 0, bytesPerS: 0 };

function progress(label, received, total) {
  const box = $('progress');
  if (received >= total) {
    box.hidden = true;
    return;
  }
  box.hidden = false;
  $('progress-bar').style.width = `${(100 * received / Math.max(1, total)).toFixed(1)}%`;
  $('progress-text').textContent = `${label}: ${(received / 1e6).toFixed(1)} / ${(total / 1e6).toFixed(1)} MB`;
}

// Downloads (or takes from the cache), verifies and parses a model once per content id. A packed
// model is previewed while it streams in: each time another level of Gaussians has arrived whole,
// its prefix is expanded (the complete model's layout, the Gaussians still to come invisible) and
// shown — added for the participants waiting on it, written over the renderer's copy of the
// previous preview (the same buffers and pipelines). The whole file is verified against its
// content id before it replaces the last preview and is cached; a file that fails takes its
// preview down with it. Returns { promise (the verified model), preview (the latest, or null),
// listeners (called with each preview) }.
const previewing = new Set();    // content ids whose renderer copy is still a preview
function loadModel(avatar) {
  const id = avatar.contentId;
  if (!models.has(id)) {
    const entry = { preview: null, listeners: new Set() };
    let layout = null, shown = 0, busy = false, latest = null;
    const onPartial = (bytes, received, total) => {
      latest = [bytes, received, total];
      if (!config.progressive || layout === false) return;
      if (!layout) {
        if (received < Math.min(total, MAX_PRELUDE_BYTES)) return;
        try {
          layout = isPackedModel(bytes.buffer.slice(0, 8)) ? packedLayout(bytes.subarray(0, received)) : false;
        } catch {
          layout = false;   // the whole file's check will say what is wrong with it
        }
        if (!layout) return;
      }
      let parts = 0;
      while (parts < layout.parts.length && layout.parts[parts].end <= received) parts++;
      // A level more than last time, and not the last one (the whole file takes that path).
      if (busy || parts - 1 <= shown || parts === layout.parts.length) return;
      busy = true;
      expandPackedPrefix(bytes.subarray(0, layout.parts[parts - 1].end)).then((p) => {
        if (entry.final || entry.failed) return;
        const model = parseModel(p.buffer);
        shown = p.levelsPresent;
        entry.preview = { model, levels: p.levelsPresent, of: p.levels, gaussians: p.gaussiansPresent };
        performance.mark(`model-preview ${id.slice(0, 8)} ${p.levelsPresent}/${p.levels}`);
        if (renderer.models.has(id)) renderer.updateModel(id, model);
        previewing.add(id);
        for (const fn of entry.listeners) fn(entry.preview);
      }).catch((e) => {
        layout = false;   // no more previews of this file: the whole one is checked as usual
        console.warn(`model ${id.slice(0, 12)}: preview of ${parts - 1} level(s) not shown: ${e.message}`);
      })
        .finally(() => {
          busy = false;
          onPartial(...latest);   // a level may have completed meanwhile
        });
    };
    entry.promise = fetchModel(avatar, { token: config.token, onPartial,
      onProgress: (r, t) => progress(`model ${avatar.name || id.slice(0, 8)}`, r, t) })
      .then(async (buffer) => {
        // Marks of a join's timeline (bench_join prints them): fetched and verified, then read.
        performance.mark(`model-verified ${id.slice(0, 8)}`);
        const model = parseModel(isPackedModel(buffer) ? await expandPackedModel(buffer) : buffer);
        performance.mark(`model-read ${id.slice(0, 8)}`);
        entry.final = model;
        if (renderer.models.has(id)) renderer.updateModel(id, model);
        if (previewing.delete(id)) lastFinalMs = performance.now();
        return model;
      });
    entry.promise.catch((e) => {
      entry.failed = true;
      models.delete(id);   // a later join may try again
      if (previewing.delete(id)) {
        // What was shown came from bytes that did not verify: take it down.
        for (const e2 of participants.values()) {
          if (e2.participant.avatar?.contentId !== id) continue;
          renderer.removeAvatar(`s${e2.participant.streamId}`);
          e2.status = 'failed';
        }
        renderer.dropModel(id);
        renderParticipants();
      }
      showError(e instanceof VerifyError ? e.message : `model ${id.slice(0, 12)}: ${e.message}`);
    });
    models.set(id, entry);
  }
  return models.get(id);
}

function renderParticipants() {
  const ul = $('participants');
  ul.replaceChildren(...[...participants.values()].map(({ participant: p, status }) => {
    const li = document.createElement('li');
    const who = p.displayName || p.identity || `participant ${p.participantId}`;
    li.textContent = `${who}${p.streamId ? ` — ${p.avatar?.name || 'avatar'} (${status || 'loading'})` : ' — watching'}`;
    li.dataset.participant = String(p.participantId);
    return li;
  }));
}

async function addParticipant(p) {
  const entry = { participant: p, jitter: new JitterBuffer(config.delayMs), coding: new PoseStreamDecoder(),
    status: p.streamId ? 'loading' : '' };
  participants.set(p.participantId, entry);
  if (p.streamId) byStream.set(p.streamId, p.participantId);
  renderParticipants();
  if (!p.streamId || !p.avatar) return;
  const key = `s${p.streamId}`, id = p.avatar.contentId;
  const loading = loadModel(p.avatar);
  const show = (model, status) => {
    if (participants.get(p.participantId) !== entry) return;   // left meanwhile
    if (!renderer.avatars.has(key)) {
      renderer.addAvatar(key, id, model);
      performance.mark(`avatar-added ${id.slice(0, 8)}`);
      lastAvatarAddedMs = performance.now();
    }
    entry.status = status;
    renderParticipants();
  };
  const onPreview = (v) => show(v.model, `preview: ${v.levels} of ${v.of} levels`);
  if (loading.preview) onPreview(loading.preview);
  loading.listeners.add(onPreview);
  try {
    show(await loading.promise, 'live');
  } catch {
    entry.status = 'failed';
    renderParticipants();
  } finally {
    loading.listeners.delete(onPreview);
  }
}

function removeParticipant(pid) {
  const e = participants.get(pid);
  if (!e) return;
  participants.delete(pid);
  if (e.participant.streamId) {
    byStream.delete(e.participant.streamId);
    renderer.removeAvatar(`s${e.participant.streamId}`);
  }
  renderParticipants();
}

function startSession() {
  session = new Session({ url: `${config.server}/v1/session`, room: config.room, token: config.token, identity: config.identity,
    displayName: config.name || config.identity, poseCoding: config.poseCoding });
  session.addEventListener('state', (e) => {
    const { state, why } = e.detail;
    const text = { connecting: 'connecting…', reconnecting: 'reconnecting…', live: `live in room ${config.room}`, waiting: why,
      refused: why, closed: 'closed' }[state] || state;
    setStatus(state, text);
    if (state === 'refused') showError(why);
  });
  session.addEventListener('welcome', (e) => {
    const w = e.detail;
    // A reconnect: the room may have changed while we were away; models stay cached.
    for (const pid of [...participants.keys()]) removeParticipant(pid);
    for (const p of w.participants) addParticipant(p);
    $('room-name').textContent = w.room;
  });
  session.addEventListener('joined', (e) => addParticipant(e.detail));
  session.addEventListener('avatars', (e) => setAvatarList(e.detail));
  session.addEventListener('left', (e) => removeParticipant(e.detail.participantId));
  session.addEventListener('frame', (e) => {
    const f = e.detail;
    const pid = byStream.get(f.streamId);
    const entry = participants.get(pid);
    if (!entry) return;
    let pose;
    try {
      pose = entry.coding.decode(f);
    } catch (err) {
      return;   // the server checks frames; a bad one is skipped
    }
    if (!pose) {   // a delta without its reference: the server sends a key frame next
      session.deltasSkipped++;
      return;
    }
    const now = clientTimeUs();
    const captureUs = Number(entry.coding.captureTimeUs);   // a delta's is relative to its reference
    entry.jitter.push(f.sequence, captureUs, pose, now);
    entry.lastPose = pose;
    entry.lastCaptureUs = captureUs;
    const ms = (now + session.offsetUs - captureUs) / 1000;
    latency.push(ms);
    if (latency.length > 120) latency.shift();
  });
  session.addEventListener('problem', (e) => showError(e.detail.message));
  session.start();
}

// ---- publishing ----
async function startPublishing(source) {
  stopPublishing();
  const avatarId = $('avatar-select').value;
  if (!avatarId) {
    showError('publish: the server hosts no avatar to publish as');
    return;
  }
  if (source.motion === 'camera') {
    await startCameraPublishing(avatarId);
    return;
  }
  let frameAt;
  let fps = config.rate;
  let label;
  if (source.bvh) {
    const track = source.bvh;
    fps = Math.min(track.fps, 60);
    frameAt = (t) => track.frames[Math.floor(t * track.fps) % track.frames.length];
    label = `${source.name} (${track.frames.length} frames at ${track.fps.toFixed(0)} fps)`;
  } else {
    frameAt = (t) => motionPose(source.motion, t);
    label = `motion ${source.motion}`;
  }
  publisher = newPublisher(avatarId);
  const t0 = performance.now();
  let sent = 0;
  publisher.addEventListener('welcome', (e) => {
    const pid = e.detail.participantId;
    const offset = params.has('offset') ? params.get('offset').split(',').map(Number) : [((pid % 5) - 2) * 0.9, 0];
    clearInterval(publisher.timer);
    publisher.timer = setInterval(() => {
      const pose = Float64Array.from(frameAt((performance.now() - t0) / 1000));
      pose[0] += offset[0] || 0;
      pose[2] += offset[1] || 0;
      if (publisher.publish(encodePose(pose))) sent++;
      $('publish-status').textContent = `publishing ${label}: ${sent} frames`;
    }, 1000 / fps);
  });
  publisher.addEventListener('state', (e) => { if (e.detail.state !== 'live') clearInterval(publisher?.timer); });
  publisher.start();
  $('stop-button').disabled = false;
  $('publish-status').textContent = `joining to publish ${label}…`;
}

// The session a page publishes through (one avatar, nothing subscribed); its refusals and problems shown.
function newPublisher(avatarId) {
  const p = new Session({ url: `${config.server}/v1/session`, room: config.room, token: config.token, identity: `${config.identity}-pub`,
    displayName: config.name || config.identity, avatarId, noSubscribe: true });
  p.addEventListener('state', (e) => { if (e.detail.state === 'refused') showError(`publish: ${e.detail.why}`); });
  p.addEventListener('problem', (e) => showError(`publish: ${e.detail.message}`));
  return p;
}

// Your camera drives your avatar: tracked on this device, only the pose parameters are sent.
let tracker = null;
let trackerStatus = null;
async function startCameraPublishing(avatarId) {
  const avatar = avatarList.find((a) => a.contentId === avatarId);
  $('camera-panel').hidden = false;
  $('publish-status').textContent = 'starting the camera…';
  try {
    const model = await loadModel(avatar).promise;
    tracker = new CameraTracker({ jointRest: model.tensors.joint_rest.view, video: $('camera-video'), overlay: $('camera-overlay'),
      maxRate: config.rate, model: params.get('tracker') || 'auto', face: params.get('face') !== '0' });
    tracker.holdOnTheSpot = $('camera-hold').checked || params.get('hold') === '1';
    $('camera-hold').checked = tracker.holdOnTheSpot;
    $('camera-hold').onchange = () => { if (tracker) tracker.holdOnTheSpot = $('camera-hold').checked; };
    await tracker.start();
  } catch (e) {
    tracker?.stop();
    tracker = null;
    $('camera-panel').hidden = true;
    showError(`camera: ${e.message}`);
    $('publish-status').textContent = 'camera off';
    return;
  }
  if (tracker.faceProblem) showError(`camera: ${tracker.faceProblem}`);
  $('camera-badge').hidden = false;
  publisher = newPublisher(avatarId);
  let sent = 0;
  tracker.addEventListener('pose', (e) => {
    if (publisher?.state === 'live' && publisher.publish(encodePose(e.detail.pose), e.detail.captureUs)) sent++;
    $('publish-status').textContent = `publishing your camera: ${sent} frames`;
  });
  tracker.addEventListener('status', (e) => { trackerStatus = e.detail; });
  tracker.addEventListener('problem', (e) => { showError(`camera: ${e.detail.message}`); stopPublishing(); });
  tracker.addEventListener('warning', (e) => showError(`camera: ${e.detail.message}`));
  publisher.start();
  $('stop-button').disabled = false;
}

function stopPublishing() {
  if (tracker) {
    tracker.stop();
    tracker = null;
    trackerStatus = null;
    $('camera-panel').hidden = true;
    $('camera-badge').hidden = true;
  }
  if (!publisher) return;
  clearInterval(publisher.timer);
  publisher.stop();
  publisher = null;
  $('stop-button').disabled = true;
  $('publish-status').textContent = 'stopped';
}

async function publishBvhFile(file) {
  try {
    const text = await file.text();
    const bvh = parseBvh(text);
    // Retarget onto the rest skeleton of the avatar we publish as (its joint_rest).
    const avatarId = $('avatar-select').value;
    const avatar = avatarList.find((a) => a.contentId === avatarId);
    const model = await loadModel(avatar).promise;
    const track = retargetBvh(bvh, model.tensors.joint_rest.view);
    // What the retarget found worth a look (a rest pose that is not a T-pose, unmapped joints).
    for (const w of track.report.warnings) console.warn(`${file.name}: ${w}`);
    bvhWarnings = track.report.warnings.map((w) => `${file.name}: ${w}`);
    await startPublishing({ bvh: track, name: file.name });
  } catch (e) {
    showError(`${file.name}: ${e.message}`);
  }
}

// ---- static scene ----
async function showScene(buffer, name, dcIsRgb) {
  try {
    const t = performance.now();
    const scene = parsePly(buffer, { dcIsRgb });
    renderer.setScene(scene.decoded);
    const { centre, radius } = frameScene(scene.decoded);
    controller.target = centre;
    controller.distance = radius / Math.tan(controller.fov * Math.PI / 360) * 1.15;
    controller.changed = true;
    sceneLoaded = true;
    $('mode').textContent = `scene ${name}: ${scene.n.toLocaleString()} Gaussians${scene.skipped ? ` (${scene.skipped} broken skipped)` : ''}, parsed in ${(performance.now() - t).toFixed(0)} ms`;
  } catch (e) {
    showError(`${name}: ${e.message}`);
  }
}

// ---- frame loop ----
function percentile(values, q) {
  if (!values.length) return NaN;
  const s = [...values].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.floor(q * s.length))];
}

function stats() {
  let drops = 0, late = 0, buffered = 0;
  const now = clientTimeUs();
  for (const e of participants.values()) {
    drops += e.jitter.gaps;
    late += e.jitter.late;
    buffered = Math.max(buffered, e.jitter.bufferedUs(now) / 1000);
  }
  return {
    state: session?.state ?? (sceneLoaded ? 'scene' : 'idle'),
    adapter: renderer?.adapterName,
    fps: counters.fps,
    framesPerSecond: counters.framesPerS,
    bytesPerSecond: counters.bytesPerS,
    framesReceived: session?.framesIn ?? 0,
    bytesReceived: session?.bytesIn ?? 0,
    poseCoding: config.poseCoding,
    deltasSkipped: session?.deltasSkipped ?? 0,
    firstAvatarFrameMs,
    fullQualityMs,
    previewing: previewing.size,
    lastAvatarAddedMs,
    roomFrameMs,
    latencyMs: percentile(latency, 0.5),
    latencyP95Ms: percentile(latency, 0.95),
    latencySamples: latency.length,
    rttMs: session?.rttMs ?? NaN,
    clockOffsetMs: (session?.offsetUs ?? 0) / 1000,
    playoutDelayMs: config.delayMs,
    bufferedMs: buffered,
    drops,
    late,
    reconnects: session?.reconnects ?? 0,
    gpu: renderer?.timings,
    size: sizeText(),
    width: config.width,
    height: config.height,
    raster: renderer?.raster,
    quadFormat: renderer?.quadFormat,
    pairs: renderer?.pairs ?? 0,
    avatars: renderer?.avatars.size ?? 0,
    participants: participants.size,
    models: { ...fetchStats },
    errors: [...errors],
    tracker: trackerStatus && { ...trackerStatus },
  };
}

function drawStats() {
  const s = stats();
  const f = (v, d = 1) => (Number.isFinite(v) ? v.toFixed(d) : '–');
  const gpu = s.gpu ? Object.entries(s.gpu).map(([k, v]) => `${k} ${f(v, 2)}`).join(' · ') : 'timestamps unavailable';
  $('stats').textContent = [
    `${f(s.fps, 0)} fps · ${s.size} · ${s.avatars} avatar(s) · ${s.pairs.toLocaleString()} ${s.raster === 'tiles' ? 'pairs' : 'splats'}`,
    `GPU ms: ${gpu}`,
    `frames in ${f(s.framesPerSecond, 0)}/s · ${f(s.bytesPerSecond / 1024, 1)} KiB/s · drops ${s.drops} · late ${s.late}`,
    `latency ${f(s.latencyMs)} ms (p95 ${f(s.latencyP95Ms)}) · playout +${s.playoutDelayMs} ms · rtt ${f(s.rttMs)} ms`,
    `models: ${s.models.downloads} downloaded (${f(s.models.downloadedBytes / 1e6)} MB), ${s.models.cacheHits} from cache · reconnects ${s.reconnects}`,
    ...(s.tracker ? [`camera: ${s.tracker.person ? 'tracking' : 'no person'} · ${s.tracker.model} model · ${f(s.tracker.fps)} fps (${f(s.tracker.ms, 0)} ms) · confidence ${f(s.tracker.confidence, 2)}`,
      s.tracker.face ? `face: ${s.tracker.face.found ? 'tracking' : 'not found'}${s.tracker.face.every > 1 ? ` every ${s.tracker.face.every} frames` : ''} (${f(s.tracker.face.ms, 0)} ms) · jaw ${f(s.tracker.face.values.jawOpen, 2)} · smile ${f((s.tracker.face.values.mouthSmileLeft + s.tracker.face.values.mouthSmileRight) / 2, 2)} · blink ${f((s.tracker.face.values.eyeBlinkLeft + s.tracker.face.values.eyeBlinkRight) / 2, 2)} · brows ${f(s.tracker.face.values.browInnerUp, 2)}`
        : 'face: off'] : []),
  ].join('\n');
}

let inflight = false;
let firstAvatarFrameMs = 0;   // performance.now() (from navigation) of the first frame with a posed avatar
let lastAvatarAddedMs = 0;    // when the latest avatar was added to the renderer
let roomFrameMs = 0;          // the first frame drawn after that: every avatar so far is in it
let lastFinalMs = 0;          // when the latest preview was replaced by its verified model
let fullQualityMs = 0;        // the first frame drawn with every avatar complete (no previews) after that
function frame() {
  requestAnimationFrame(frame);
  const t = performance.now();
  if (t - counters.at >= 500) {
    const dt = (t - counters.at) / 1000;
    const framesIn = session?.framesIn ?? 0, bytesIn = session?.bytesIn ?? 0;
    counters.fps = counters.rendered / dt;
    counters.framesPerS = (framesIn - counters.framesIn) / dt;
    counters.bytesPerS = (bytesIn - counters.bytesIn) / dt;
    Object.assign(counters, { rendered: 0, framesIn, bytesIn, at: t });
    drawStats();
  }
  // One frame in flight at most: a slow GPU lowers the frame rate instead of queueing latency.
  if (frozen || !renderer || inflight) return;
  const now = clientTimeUs();
  for (const e of participants.values()) {
    const sid = e.participant.streamId;
    if (sid) renderer.setPose(`s${sid}`, e.jitter.sample(now));
  }
  // A static view (a scene, an empty room) is drawn again only when the camera moves.
  if (!controller.changed && !renderer.layoutDirty && renderer.avatars.size === 0) return;
  controller.changed = false;
  try {
    if (renderer.render(controller.camera(config.width, config.height))) {
      counters.rendered++;
      inflight = true;
      // The first frame that shows a posed avatar, once the GPU has done it (time to join).
      const first = !firstAvatarFrameMs && [...renderer.avatars.values()].some((a) => a.pose && a.visible);
      const submitted = performance.now();
      renderer.device.queue.onSubmittedWorkDone().then(() => {
        inflight = false;
        if (first && !firstAvatarFrameMs) firstAvatarFrameMs = performance.now();
        if (lastAvatarAddedMs && submitted >= lastAvatarAddedMs && roomFrameMs < lastAvatarAddedMs) roomFrameMs = performance.now();
        const complete = Math.max(lastFinalMs, lastAvatarAddedMs);
        if (complete && !previewing.size && submitted >= complete && fullQualityMs < complete) fullQualityMs = performance.now();
      }, () => { inflight = false; });
    }
  } catch (e) {
    frozen = true;
    showError(`render: ${e.message}`);
  }
}

// ---- the image size: the view's CSS size × devicePixelRatio × the render scale, capped ----
function fitCanvas() {
  if (config.fixedSize) return;
  const rect = $('canvas').getBoundingClientRect();
  const dpr = window.devicePixelRatio || 1;
  let w = rect.width * dpr * config.scale, h = rect.height * dpr * config.scale;
  const over = Math.sqrt(config.maxPixels / Math.max(1, w * h));
  if (over < 1) { w *= over; h *= over; }
  const width = Math.max(16, Math.min(4096, Math.round(w))), height = Math.max(16, Math.min(4096, Math.round(h)));
  if (width === config.width && height === config.height) return;
  Object.assign(config, { width, height });
  if (controller) controller.changed = true;
  $('size-note').textContent = sizeText();
}
function sizeText() {
  if (config.fixedSize) return `${config.width}x${config.height} (fixed)`;
  const rect = $('canvas').getBoundingClientRect();
  return `${config.width}x${config.height} (view ${Math.round(rect.width)}x${Math.round(rect.height)} × dpr ${window.devicePixelRatio || 1} × scale ${config.scale}, cap ${(config.maxPixels / 1e6).toFixed(1)} MP)`;
}

// ---- hooks for tests and the benchmark ----
const hooks = {
  config, stats, errors,
  // Renders one avatar (content id) with a pose (79 numbers) and a camera, alone, and freezes the
  // view on it. Resolves once the image is on the canvas.
  async renderFixed({ contentId, pose, camera, background = [1, 1, 1] }) {
    checkCamera(camera);
    if (!Array.isArray(pose) || pose.length !== 79 || !pose.every(Number.isFinite)) throw new Error('renderFixed: pose must be 79 finite numbers');
    const avatar = avatarList.find((a) => a.contentId === contentId);
    if (!avatar) throw new Error(`renderFixed: avatar ${contentId} is not hosted`);
    const model = await loadModel(avatar).promise;
    frozen = true;
    $('stats').hidden = true;   // the canvas alone, for a pixel comparison
    for (const a of renderer.avatars.values()) a.visible = false;
    renderer.setScene(null);
    renderer.addAvatar('fixed', contentId, model);
    renderer.setPose('fixed', Float64Array.from(pose));
    await renderer.renderComplete(camera, background);
    return { width: camera.width, height: camera.height, pairs: renderer.pairs };
  },
  // Renders `frames` frames back to back at the current content; GPU time per stage and wall FPS.
  // With `motion`, every frame takes the next pose of that motion (30 fps), so every frame decodes
  // the avatar again, as a streamed one does.
  async bench({ frames = 30, width = 1920, height = 1080, azimuth = 0, pose = null, contentId = null, motion = null } = {}) {
    frozen = true;
    if (contentId) {
      const avatar = avatarList.find((a) => a.contentId === contentId);
      const model = await loadModel(avatar).promise;
      for (const a of renderer.avatars.values()) a.visible = false;
      renderer.addAvatar('bench', contentId, model);
      renderer.setPose('bench', Float64Array.from(pose || new Array(79).fill(0)));
    }
    const camera = contentId ? orbit([0, 0.9, 0], azimuth, 5, 3.2, width, height, 40) : controller.camera(width, height);
    await renderer.renderComplete(camera);   // warm-up: buffers sized, pipelines compiled
    const sums = {};
    let measured = 0;
    const ms = [];
    const t0 = performance.now();
    for (let i = 0; i < frames; i++) {
      renderer.timings = null;
      const f0 = performance.now();
      if (contentId && motion) renderer.setPose('bench', motionPose(motion, (i + 1) / 30));
      renderer.render(camera);
      await renderer.device.queue.onSubmittedWorkDone();
      ms.push(performance.now() - f0);
      for (let k = 0; k < 50 && !renderer.timings && renderer.timestamps; k++) await new Promise((r) => setTimeout(r, 0));
      if (renderer.timings) {
        measured++;
        for (const [k, v] of Object.entries(renderer.timings)) sums[k] = (sums[k] || 0) + v;
      }
    }
    const wall = (performance.now() - t0) / frames;
    const gpu = {};
    for (const [k, v] of Object.entries(sums)) gpu[k] = v / measured;
    return { frames, width, height, msPerFrame: wall, fps: 1000 / wall, ms, gpu, pairs: renderer.pairs, gaussians: renderer.cap.gaussians,
      adapter: renderer.adapterName, raster: renderer.raster };
  },
  // Renders the loaded static scene from an orbit around its framing; returns the camera used.
  async renderScene({ azimuth = 0, elevation = 20, width = 320, height = 240, fov = 40 } = {}) {
    if (!sceneLoaded) throw new Error('renderScene: no scene loaded');
    frozen = true;
    $('stats').hidden = true;
    const camera = orbit(controller.target, azimuth, elevation, controller.distance, width, height, fov);
    await renderer.renderComplete(camera);
    return { camera, pairs: renderer.pairs };
  },
  resume() {
    frozen = false;
    $('stats').hidden = false;
    renderer.removeAvatar('fixed');
    for (const a of renderer.avatars.values()) a.visible = true;
  },
  async loadSceneUrl(url, dcIsRgb = false) {
    const res = await fetch(url);
    if (!res.ok) throw new Error(`scene: HTTP ${res.status} from ${url}`);
    await showScene(await res.arrayBuffer(), url.split('/').pop(), dcIsRgb);
  },
  defaultCamera: async (contentId) => defaultCamera(await loadModel(avatarList.find((a) => a.contentId === contentId)).promise),
  avatars: () => avatarList.map((a) => ({ contentId: a.contentId, name: a.name, sizeBytes: Number(a.sizeBytes) })),
  participants: () => [...participants.values()].map((e) => ({ id: e.participant.participantId, identity: e.participant.identity,
    streamId: e.participant.streamId, status: e.status, frames: e.jitter.received, lastPose: e.lastPose ? [...e.lastPose] : null,
    lastCaptureUs: e.lastCaptureUs ?? null })),
  publishMotion: (motion) => startPublishing({ motion }),
  camera: () => controller && { distance: controller.distance, azimuth: controller.azimuth, elevation: controller.elevation, target: [...controller.target] },
  bvhWarnings: () => bvhWarnings,
  stopPublishing,
};
let avatarList = [];
let bvhWarnings = [];   // of the last BVH published from this page
// The avatars one may publish as: from GET /v1/avatars, and again when the server announces a change.
function setAvatarList(list) {
  avatarList = list;
  const select = $('avatar-select');
  const chosen = select.value;
  select.replaceChildren(...avatarList.map((a) => new Option(`${a.name} (${(Number(a.numGaussians) / 1000).toFixed(0)}K)`, a.contentId)));
  if (avatarList.some((a) => a.contentId === chosen)) select.value = chosen;
}
let readyResolve;
hooks.ready = new Promise((r) => { readyResolve = r; });
window.splatcast = hooks;

// ---- start ----
async function main() {
  const canvas = $('canvas');
  canvas.width = config.width;
  canvas.height = config.height;
  if (!config.fixedSize) {
    $('view').classList.add('fill');
    fitCanvas();
    new ResizeObserver(fitCanvas).observe($('view'));
    window.addEventListener('resize', fitCanvas);   // a devicePixelRatio change (zoom, another screen)
  }
  const scaleSelect = $('scale-select');
  if (![...scaleSelect.options].some((o) => Number(o.value) === config.scale)) scaleSelect.append(new Option(String(config.scale), String(config.scale)));
  scaleSelect.value = String(config.scale);
  scaleSelect.onchange = () => { config.scale = Number(scaleSelect.value); fitCanvas(); };
  // The side panel folds away on a narrow screen; the header button brings it back.
  const panel = $('panel'), toggle = $('panel-toggle');
  const fold = (folded) => { panel.classList.toggle('folded', folded); toggle.setAttribute('aria-expanded', String(!folded)); };
  fold(window.matchMedia('(max-width: 700px)').matches);
  toggle.onclick = () => { fold(!panel.classList.contains('folded')); fitCanvas(); };
  // While the camera is on a header badge says so; on a phone it unfolds the panel with the preview.
  $('camera-badge').onclick = () => { if (panel.classList.contains('folded')) { fold(false); fitCanvas(); } $('camera-panel').scrollIntoView({ block: 'nearest' }); };
  let gpu;
  try {
    gpu = await requestDevice({ quadTarget: config.target });
  } catch (e) {
    setStatus('error', 'WebGPU unavailable');
    showError(e.message);
    readyResolve({ ok: false, error: e.message });
    return;
  }
  renderer = new Renderer(gpu, canvas, { raster: config.raster });
  controller = new OrbitController(canvas);
  $('mode').textContent = `WebGPU: ${gpu.adapterName} (${config.raster}${config.raster === 'quads' ? `, ${gpu.quadFormat}` : ''})`;
  for (const m of MOTION_NAMES) $('motion-select').append(new Option(m, m));
  // Avatars the server hosts (to publish as).
  try {
    const res = await fetch(new URL('/v1/avatars', config.server.replace(/^ws/, 'http')),
      config.token ? { headers: { Authorization: `Bearer ${config.token}` } } : {});
    if (!res.ok) throw new Error(`HTTP ${res.status}`);
    const list = await res.json();
    setAvatarList(list.avatars.map((a) => ({ contentId: a.content_id, sizeBytes: a.size_bytes, url: a.url, name: a.name, numGaussians: a.num_gaussians })));
  } catch (e) {
    if (!config.scene) showError(`cannot list the server's avatars: ${e.message}`);
  }
  $('publish-button').onclick = () => {
    const file = $('bvh-input').files[0];
    if (file) publishBvhFile(file);
    else startPublishing({ motion: $('motion-select').value });
  };
  $('stop-button').onclick = stopPublishing;
  $('camera-button').onclick = () => startPublishing({ motion: 'camera' });
  $('camera-stop').onclick = stopPublishing;
  $('ply-input').onchange = async () => {
    const file = $('ply-input').files[0];
    if (file) await showScene(await file.arrayBuffer(), file.name, $('dc-rgb').checked);
  };
  const view = $('view');
  view.addEventListener('dragover', (e) => { e.preventDefault(); $('drop-hint').hidden = false; });
  view.addEventListener('dragleave', () => { $('drop-hint').hidden = true; });
  view.addEventListener('drop', async (e) => {
    e.preventDefault();
    $('drop-hint').hidden = true;
    const file = e.dataTransfer.files[0];
    if (!file) return;
    if (/\.bvh$/i.test(file.name)) publishBvhFile(file);
    else if (/\.ply$/i.test(file.name)) await showScene(await file.arrayBuffer(), file.name, $('dc-rgb').checked);
    else showError(`${file.name}: drop a .bvh (to publish) or a .ply (to view)`);
  });
  $('room-name').textContent = config.room;
  if (config.scene) {
    setStatus('live', 'static scene');
    await hooks.loadSceneUrl(config.scene).catch((e) => showError(e.message));
  } else {
    startSession();
    if (config.publish) startPublishing({ motion: config.publish });
  }
  requestAnimationFrame(frame);
  readyResolve({ ok: true, adapter: gpu.adapterName });
}

main().catch((e) => {
  showError(`startup: ${e.message}`);
  readyResolve({ ok: false, error: e.message });
});
