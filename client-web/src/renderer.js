// The WebGPU pipeline, pass for pass the Vulkan renderer's (DESIGN.md §4–§5b): the model's f16
// tensors uploaded once as 32-bit words (unpacked in the shaders, no shader-f16), then per frame
// decode (MLPs, node correctives, per-Gaussian correctives, LBS) → project → scan → emit keys → a
// stable radix sort on the GPU → either the sorted-quad path (the default: one 16-bit depth key per
// visible splat, 2 radix passes, quads blended back to front into a float target (RGBA16F) by
// the raster pipeline, then over the background onto the canvas) or the tile path (`?raster=tiles`:
// (tile, depth) keys per pair, 6 passes, tile ranges, the compute tile raster — exact to the CPU
// reference). Several avatars (a room) are decoded into one cloud and sorted together.
import * as wgsl from '../gen/shaders.js';
import { Counters, DecodedGaussian, DTYPES, FRUSTUM_CLAMP, FrameInputs, NO_ROW, PASSES, ProjectedSplat, Push, RasterParams, SCAN_BLOCK,
  TENSORS, THETA_SIZE, TILE, offsetOf, writePush, writeRasterParams } from '../gen/contract.js';
import { forwardKinematics } from './pose.js';

// Sizes and layouts from the contract (contract/contract.def → gen/contract.js).
const GROUP = PASSES.project.workgroup[0];  // the one-dimensional passes' width
const DECODED_BYTES = DecodedGaussian.bytes;
const SPLAT_BYTES = ProjectedSplat.bytes;
const PARAMS_BYTES = RasterParams.bytes;
const COUNTERS_BYTES = Counters.bytes;
const COUNTERS_DRAW = offsetOf(Counters, 'draw');         // the quads' indirect draw
const COUNTERS_DEPTH = offsetOf(Counters, 'depth_min');   // depth_min, depth_max: reset before every frame
const COUNTERS_DISPATCH = offsetOf(Counters, 'dispatch');           // the per-pair passes' indirect dispatch
const COUNTERS_SCAN_DISPATCH = offsetOf(Counters, 'scan_dispatch'); // the histogram scans'
const QUAD_KEY_BITS = 16;     // depth quantised over the visible range: 2 radix passes
// The quads' blend target: RGBA16F on a GPU (half the bytes of RGBA32F in tile memory and in
// bandwidth: what phones and laptops are built for); RGBA32F where the adapter is the CPU
// (SwiftShader) and blends it — there no conversion to half is done, which measured 1.5× faster
// for the donut (docs/decisions.md). `?target=f16|f32` chooses by hand.
export const QUAD_TARGETS = { f16: 'rgba16float', f32: 'rgba32float' };
const FRAME_BYTES = FrameInputs.bytes;
const FRAME_SKIN = offsetOf(FrameInputs, 'skin') / 4;
const PUSH_STRIDE = 256;      // minUniformBufferOffsetAlignment
// The decode passes' overridable constants of the tensors' word offsets.
const OFFSET_TENSORS = TENSORS.filter((t) => t.offsetConstant);
// Which buffers each compute pass binds (binding id -> 'r' read-only | 'w'), from the contract; the
// raster set's ids: 0 params, 1 cloud, 2 splats, 3 offsets, 4 counters, 5 keys_lo, 6 keys_hi, 7 values,
// 8 hist, 9 sums, 10 ranges, 11 image (12, the Vulkan quads' HDR words, has no WebGPU pass).
const RASTER_PASSES = Object.fromEntries(Object.entries(PASSES).filter(([name, p]) => p.set === 'raster' && wgsl[name]));
// The decode set's: 0 frame, 1 features, 2 node deltas, 3 decoded (a slice of the cloud), 4 model, 5 rows.
const DECODE_PASSES = Object.fromEntries(Object.entries(PASSES).filter(([, p]) => p.set === 'decode').map(([name, p]) => [name, p.bind]));
// Timestamp slots: one pass per stage.
export const STAGES = ['decode', 'project', 'sort', 'raster'];
export const RASTER_PATHS = ['quads', 'tiles'];

export class RendererError extends Error {}

export async function requestDevice({ quadTarget = 'auto' } = {}) {
  if (!navigator.gpu) throw new RendererError('WebGPU is not available in this browser (navigator.gpu is missing). Use a recent Chrome/Chromium or Edge, or start Chromium with --enable-unsafe-webgpu.');
  const adapter = await navigator.gpu.requestAdapter({ powerPreference: 'high-performance' });
  if (!adapter) throw new RendererError('WebGPU is present but no GPU adapter is available (blocklisted GPU or disabled in the browser settings).');
  const timestamps = adapter.features.has('timestamp-query');
  const cpuAdapter = adapter.info?.architecture === 'swiftshader' || adapter.isFallbackAdapter === true;
  const f32Blend = adapter.features.has('float32-blendable');
  const target = quadTarget === 'f32' && f32Blend ? 'f32' : quadTarget === 'f16' ? 'f16' : cpuAdapter && f32Blend ? 'f32' : 'f16';
  const want = (name, value) => Math.min(adapter.limits[name], value);
  const device = await adapter.requestDevice({
    requiredFeatures: [...(timestamps ? ['timestamp-query'] : []), ...(target === 'f32' ? ['float32-blendable'] : [])],
    requiredLimits: {
      maxStorageBufferBindingSize: want('maxStorageBufferBindingSize', 1 << 30),
      maxBufferSize: want('maxBufferSize', 1 << 30),
      maxStorageBuffersPerShaderStage: want('maxStorageBuffersPerShaderStage', 8),
    },
  });
  const info = adapter.info || {};
  return { device, timestamps, quadFormat: QUAD_TARGETS[target],
    adapterName: [info.vendor, info.architecture, info.description].filter(Boolean).join(' ') || 'unknown adapter' };
}

export class Renderer {
  constructor(gpu, canvas, { raster = 'quads' } = {}) {
    if (!RASTER_PATHS.includes(raster)) throw new RendererError(`raster path '${raster}': use quads or tiles`);
    this.raster = raster;
    this.device = gpu.device;
    this.timestamps = gpu.timestamps;
    this.adapterName = gpu.adapterName;
    this.quadFormat = gpu.quadFormat || QUAD_TARGETS.f16;
    this.canvas = canvas;
    this.avatars = new Map();     // key -> per-avatar decode state
    this.models = new Map();      // content id -> uploaded model (buffers, pipelines)
    this.scene = null;            // static cloud (PLY) buffer
    this.cap = { gaussians: 0, pairs: 0, tiles: 0, pixels: 0 };
    this.buffers = {};
    this.timings = null;          // ms per stage of the last measured frame
    this.pairs = 0;
    this.lost = null;
    this.device.lost.then((info) => { this.lost = info.message || 'the GPU device was lost'; });
    this.device.onuncapturederror = (e) => { this.lastError = e.error.message; console.error('webgpu:', e.error.message); };
    // Setup inside error scopes: a pipeline or buffer the device refuses is named now (the
    // scope's error is logged like an uncaptured one), not found later as a black canvas.
    this.device.pushErrorScope('out-of-memory');
    this.device.pushErrorScope('validation');
    this.init();
    this.setupChecked = Promise.all([this.device.popErrorScope(), this.device.popErrorScope()]).then((errors) => {
      for (const e of errors.filter(Boolean)) { this.lastError = e.message; console.error('webgpu (setup):', e.message); }
    });
  }

  init() {
    const d = this.device;
    this.pushLayout = d.createBindGroupLayout({ entries: [{ binding: 0, visibility: GPUShaderStage.COMPUTE, buffer: { type: 'uniform', hasDynamicOffset: true } }] });
    this.pipelines = {};
    this.layouts = {};
    for (const [name, pass] of Object.entries(RASTER_PASSES)) {
      const layout = this.layoutOf(pass.bind);
      this.layouts[name] = layout;
      const module = d.createShaderModule({ label: name, code: wgsl[name] });
      this.pipelines[name] = d.createComputePipeline({ label: name,
        layout: d.createPipelineLayout({ bindGroupLayouts: pass.push ? [layout, this.pushLayout] : [layout] }),
        compute: { module, entryPoint: 'main' } });
    }
    for (const [name, bind] of Object.entries(DECODE_PASSES)) {
      this.layouts[name] = this.layoutOf(bind);
      this.modules = this.modules || {};
      this.modules[name] = d.createShaderModule({ label: name, code: wgsl[name] });
    }
    // Present: a render pipeline reading the image words.
    this.format = navigator.gpu.getPreferredCanvasFormat();
    this.context = this.canvas.getContext('webgpu');
    this.context.configure({ device: d, format: this.format, alphaMode: 'opaque' });
    this.presentLayout = d.createBindGroupLayout({ entries: [
      { binding: 0, visibility: GPUShaderStage.FRAGMENT, buffer: { type: 'read-only-storage' } },
      { binding: 11, visibility: GPUShaderStage.FRAGMENT, buffer: { type: 'read-only-storage' } }] });
    const pm = d.createShaderModule({ label: 'present', code: wgsl.present });
    this.present = d.createRenderPipeline({ label: 'present', layout: d.createPipelineLayout({ bindGroupLayouts: [this.presentLayout] }),
      vertex: { module: pm, entryPoint: 'vs' }, fragment: { module: pm, entryPoint: 'fs', targets: [{ format: this.format }] },
      primitive: { topology: 'triangle-list' } });
    // The sorted-quad path: instanced quads into an RGBA16F target, then over the background.
    const readOnly = (visibility) => ({ visibility, buffer: { type: 'read-only-storage' } });
    this.quadLayout = d.createBindGroupLayout({ entries: [0, 2, 4, 7].map((binding) => ({ binding, ...readOnly(GPUShaderStage.VERTEX) })) });
    const qm = d.createShaderModule({ label: 'quad', code: wgsl.quad });
    const over = { srcFactor: 'one', dstFactor: 'one-minus-src-alpha', operation: 'add' };
    this.quadPipeline = d.createRenderPipeline({ label: 'quad splats', layout: d.createPipelineLayout({ bindGroupLayouts: [this.quadLayout] }),
      vertex: { module: qm, entryPoint: 'vs' },
      fragment: { module: qm, entryPoint: 'fs', targets: [{ format: this.quadFormat, blend: { color: over, alpha: over } }] },
      primitive: { topology: 'triangle-list' } });
    this.presentQuadsLayout = d.createBindGroupLayout({ entries: [
      { binding: 0, ...readOnly(GPUShaderStage.FRAGMENT) },
      { binding: 1, visibility: GPUShaderStage.FRAGMENT, texture: { sampleType: 'unfilterable-float' } }] });
    const pq = d.createShaderModule({ label: 'present quads', code: wgsl.present_quads });
    this.presentQuads = d.createRenderPipeline({ label: 'present quads', layout: d.createPipelineLayout({ bindGroupLayouts: [this.presentQuadsLayout] }),
      vertex: { module: pq, entryPoint: 'vs' }, fragment: { module: pq, entryPoint: 'fs', targets: [{ format: this.format }] },
      primitive: { topology: 'triangle-list' } });
    this.quadTarget = null;
    const S = GPUBufferUsage.STORAGE, C = GPUBufferUsage.COPY_DST;
    this.buffers.params = d.createBuffer({ label: 'raster params', size: PARAMS_BYTES, usage: S | C });
    // COPY_DST: the depth range is reset from the CPU every frame (queue.writeBuffer below).
    this.buffers.counters = d.createBuffer({ label: 'counters', size: COUNTERS_BYTES, usage: S | GPUBufferUsage.INDIRECT | GPUBufferUsage.COPY_SRC | GPUBufferUsage.COPY_DST });
    // Push slots: 0 = scans of offsets, 1..6 = the tile path's radix passes, 7..8 the quads'. They
    // depend only on the pair capacity: written when it changes, not every frame.
    this.push = d.createBuffer({ label: 'push constants', size: PUSH_STRIDE * 9, usage: GPUBufferUsage.UNIFORM | C });
    this.pushCapacity = -1;
    this.paramsView = new DataView(new ArrayBuffer(PARAMS_BYTES));
    this.depthReset = new Uint32Array([0xffffffff, 0]);
    this.pushGroup = d.createBindGroup({ layout: this.pushLayout, entries: [{ binding: 0, resource: { buffer: this.push, size: Push.bytes } }] });
    this.countersRead = [0, 1].map((i) => ({ buffer: d.createBuffer({ label: `counters readback ${i}`, size: COUNTERS_BYTES, usage: GPUBufferUsage.MAP_READ | C }), busy: false }));
    if (this.timestamps) {
      this.querySet = d.createQuerySet({ type: 'timestamp', count: 2 * STAGES.length });
      this.queryResolve = d.createBuffer({ size: 16 * STAGES.length, usage: GPUBufferUsage.QUERY_RESOLVE | GPUBufferUsage.COPY_SRC });
      this.queryRead = d.createBuffer({ size: 16 * STAGES.length, usage: GPUBufferUsage.MAP_READ | C });
      this.queryBusy = false;
    }
  }

  layoutOf(bind) {
    return this.device.createBindGroupLayout({ entries: Object.entries(bind).map(([b, mode]) => ({
      binding: Number(b), visibility: GPUShaderStage.COMPUTE, buffer: { type: mode === 'r' ? 'read-only-storage' : 'storage' } })) });
  }

  // Uploads a parsed model (model.js) once per content id (`modelId`), shared by every avatar that
  // uses it; `key` names the avatar instance (a participant's stream, or 'test').
  model(modelId, model) {
    let m = this.models.get(modelId);
    if (m) return m;
    const d = this.device;
    const c = model.counts;
    if (c.H > 256) throw new RendererError(`hidden size ${c.H} is above the web client's 256`);
    const S = GPUBufferUsage.STORAGE, C = GPUBufferUsage.COPY_DST;
    const size = model.bytes.byteLength;
    const modelBuf = d.createBuffer({ label: `model ${modelId.slice(0, 12)}`, size: Math.ceil(size / 4) * 4, usage: S | C, mappedAtCreation: true });
    new Uint8Array(modelBuf.getMappedRange()).set(model.bytes);
    modelBuf.unmap();
    const rows = new Uint32Array(3 * c.N).fill(NO_ROW);
    ['bs_rotation_index', 'bs_scale_index', 'bs_color_index'].forEach((name, a) => {
      const kept = model.tensors[name].view;
      for (let r = 0; r < kept.length; r++) rows[a * c.N + kept[r]] = r;
    });
    const rowsBuf = d.createBuffer({ label: `kept rows ${modelId.slice(0, 12)}`, size: rows.byteLength, usage: S | C });
    d.queue.writeBuffer(rowsBuf, 0, rows);
    const constants = { N: c.N, G: c.G, B: c.B, H: c.H, NS: c.Ns, NODE_INDEX_U32: model.tensors.node_index.dtype === DTYPES.u32[0] ? 1 : 0 };
    for (const t of OFFSET_TENSORS) constants[t.offsetConstant] = model.tensors[t.name].offset / 4;
    const pipelines = {};
    for (const name of Object.keys(DECODE_PASSES)) {
      pipelines[name] = d.createComputePipeline({ label: `${name} ${modelId.slice(0, 12)}`,
        layout: d.createPipelineLayout({ bindGroupLayouts: [this.layouts[name]] }),
        compute: { module: this.modules[name], entryPoint: 'main', constants } });
    }
    m = { id: modelId, model, counts: c, modelBuf, rowsBuf, pipelines, users: 0 };
    this.models.set(modelId, m);
    return m;
  }

  // Writes `model` over the renderer's copy of content id `modelId` (a preview refined, or
  // replaced by the verified model): the same layout (counts, tensor offsets, kept lists), so
  // the buffers, pipelines and bind groups stay. Returns false when the model is not uploaded.
  updateModel(modelId, model) {
    const m = this.models.get(modelId);
    if (!m) return false;
    const same = model.bytes.byteLength === m.model.bytes.byteLength &&
      ['bs_rotation_index', 'bs_scale_index', 'bs_color_index'].every((name) => {
        const a = model.tensors[name], b = m.model.tensors[name];
        return a.offset === b.offset && a.view.length === b.view.length && a.view.every((v, i) => v === b.view[i]);
      });
    if (!same) throw new RendererError(`model ${modelId.slice(0, 12)}: its update changes the layout (a preview must have the complete model's)`);
    const padded = new Uint8Array(Math.ceil(model.bytes.byteLength / 4) * 4);
    padded.set(model.bytes);
    this.device.queue.writeBuffer(m.modelBuf, 0, padded);
    m.model = model;
    this.layoutDirty = true;
    return true;
  }

  // Forgets content id `modelId` (its avatars removed first): a preview whose file failed verification.
  dropModel(modelId) {
    const m = this.models.get(modelId);
    if (!m) return;
    for (const a of this.avatars.values()) if (a.shared === m) this.removeAvatar(a.key);
    m.modelBuf.destroy();
    m.rowsBuf.destroy();
    this.models.delete(modelId);
  }

  addAvatar(key, modelId, model) {
    this.removeAvatar(key);
    const d = this.device;
    const m = this.model(modelId, model);
    m.users++;
    const c = m.counts;
    const S = GPUBufferUsage.STORAGE;
    const a = {
      key, shared: m, counts: c, pipelines: m.pipelines,
      frame: d.createBuffer({ label: `frame ${key}`, size: FRAME_BYTES, usage: S | GPUBufferUsage.COPY_DST }),
      features: d.createBuffer({ label: `features ${key}`, size: c.G * c.B * 4, usage: S }),
      nodes: d.createBuffer({ label: `node deltas ${key}`, size: c.Ns * 16, usage: S }),
      frameData: new Float32Array(FRAME_BYTES / 4),
      parents: model.manifest.parents,
      jointRest: model.tensors.joint_rest.view,
      pose: null, visible: true, groups: null, base: 0,
    };
    this.avatars.set(key, a);
    this.layoutDirty = true;
    return a;
  }

  removeAvatar(key) {
    const a = this.avatars.get(key);
    if (!a) return;
    for (const b of [a.frame, a.features, a.nodes]) b.destroy();
    this.avatars.delete(key);
    // The model's buffers stay for the next avatar of the same content id (a reconnect, a rejoin).
    a.shared.users--;
    this.layoutDirty = true;
  }

  // A static scene: DecodedGaussian records (Float32Array, 16 floats each).
  setScene(decoded) {
    if (this.scene) this.scene.buffer.destroy();
    this.scene = null;
    if (!decoded) { this.layoutDirty = true; return; }
    const n = decoded.length / (DECODED_BYTES / 4);
    const buffer = this.device.createBuffer({ label: 'scene', size: decoded.byteLength, usage: GPUBufferUsage.STORAGE | GPUBufferUsage.COPY_SRC | GPUBufferUsage.COPY_DST });
    this.device.queue.writeBuffer(buffer, 0, decoded);
    this.scene = { buffer, n };
    this.layoutDirty = true;
  }

  setPose(key, pose, visible = true) {
    const a = this.avatars.get(key);
    if (!a) return;
    a.pose = pose;
    a.visible = visible;
  }

  // Every buffer of a size that depends on the content and the image; bind groups are rebuilt when one grows.
  ensure(gaussians, pairs, tiles, pixels) {
    const d = this.device;
    const cap = this.cap;
    let changed = false;
    const S = GPUBufferUsage.STORAGE;
    const grow = (name, bytes, usage, label) => {
      if (this.buffers[name]) this.buffers[name].destroy();
      this.buffers[name] = d.createBuffer({ label, size: Math.max(16, bytes), usage });
      changed = true;
    };
    if (gaussians > cap.gaussians) {
      cap.gaussians = gaussians;
      grow('cloud', gaussians * DECODED_BYTES, S | GPUBufferUsage.COPY_DST | GPUBufferUsage.COPY_SRC, 'decoded Gaussians');
      grow('splats', gaussians * SPLAT_BYTES, S, 'projected splats');
      grow('offsets', gaussians * 4, S, 'tile offsets');
    }
    if (pairs > cap.pairs) {
      cap.pairs = Math.ceil(pairs / GROUP) * GROUP;
      for (const k of ['keys_lo', 'keys_hi', 'values']) grow(k, cap.pairs * 8, S | GPUBufferUsage.COPY_SRC, k);
      grow('hist', cap.pairs * 4, S, 'radix histograms');
    }
    if (changed) grow('sums', (Math.max(Math.ceil(cap.gaussians / GROUP), Math.ceil(cap.pairs / GROUP)) + 1) * 4, S, 'scan sums');
    if (tiles > cap.tiles) {
      cap.tiles = tiles;
      grow('ranges', tiles * 8, S | GPUBufferUsage.COPY_DST, 'tile ranges');
    }
    if (pixels > cap.pixels) {
      cap.pixels = pixels;
      grow('image', pixels * 4, S | GPUBufferUsage.COPY_SRC, 'image');
    }
    if (changed) this.groups = null;
  }

  rasterGroups() {
    if (this.groups) return this.groups;
    const b = this.buffers;
    const byId = [b.params, b.cloud, b.splats, b.offsets, b.counters, b.keys_lo, b.keys_hi, b.values, b.hist, b.sums, b.ranges, b.image];
    const groups = {};
    for (const [name, pass] of Object.entries(RASTER_PASSES)) {
      groups[name] = this.device.createBindGroup({ layout: this.layouts[name],
        entries: Object.keys(pass.bind).map((id) => ({ binding: Number(id), resource: { buffer: byId[id] } })) });
    }
    groups.present = this.device.createBindGroup({ layout: this.presentLayout,
      entries: [{ binding: 0, resource: { buffer: b.params } }, { binding: 11, resource: { buffer: b.image } }] });
    groups.quad = this.device.createBindGroup({ layout: this.quadLayout,
      entries: [0, 2, 4, 7].map((id) => ({ binding: id, resource: { buffer: byId[id] } })) });
    this.groups = groups;
    this.avatarGroupsStale = true;
    return groups;
  }

  // Where each avatar's decoded Gaussians go in the shared cloud.
  // Slices start 4-Gaussian aligned (256 bytes, WebGPU's storage offset alignment); the gaps hold
  // zero records, whose opacity 0 the projection culls.
  layoutCloud() {
    let base = this.scene ? this.scene.n : 0;
    for (const a of this.avatars.values()) {
      a.base = Math.ceil(base / 4) * 4;
      base = a.base + a.counts.N;
    }
    return base;
  }

  avatarGroups(a) {
    const d = this.device;
    const slice = { buffer: this.buffers.cloud, offset: a.base * DECODED_BYTES, size: a.counts.N * DECODED_BYTES };
    const buffers = { 0: { buffer: a.frame }, 1: { buffer: a.features }, 2: { buffer: a.nodes }, 3: slice, 4: { buffer: a.shared.modelBuf }, 5: { buffer: a.shared.rowsBuf } };
    a.groups = {};
    for (const [name, bind] of Object.entries(DECODE_PASSES)) {
      a.groups[name] = d.createBindGroup({ layout: this.layouts[name], entries: Object.keys(bind).map((id) => ({ binding: Number(id), resource: buffers[id] })) });
    }
  }

  // The quads' RGBA16F target at the image size, and the bind group that presents it.
  ensureQuadTarget(w, h) {
    const t = this.quadTarget;
    if (t && t.w === w && t.h === h && t.params === this.buffers.params) return t;
    if (t) t.texture.destroy();
    const texture = this.device.createTexture({ label: `quad target (${this.quadFormat})`, size: [w, h], format: this.quadFormat,
      usage: GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.TEXTURE_BINDING });
    const view = texture.createView();
    const present = this.device.createBindGroup({ layout: this.presentQuadsLayout,
      entries: [{ binding: 0, resource: { buffer: this.buffers.params } }, { binding: 1, resource: view }] });
    this.quadTarget = { w, h, texture, view, present, params: this.buffers.params };
    return this.quadTarget;
  }

  writePush() {
    if (this.pushCapacity === this.cap.pairs) return;
    const cap = this.cap.pairs;
    const push = new DataView(new ArrayBuffer(9 * PUSH_STRIDE));
    const slot = (k, shift, word, src, dst) => writePush(push, { shift, word, src, dst, scan_target: 1 }, k * PUSH_STRIDE);
    for (let pass = 0; pass < 6; pass++) slot(pass + 1, 8 * (pass % 4), pass < 4 ? 0 : 1, (pass % 2) * cap, ((pass + 1) % 2) * cap);
    for (let pass = 0; pass < QUAD_KEY_BITS / 8; pass++) slot(7 + pass, 8 * pass, 0, (pass % 2) * cap, ((pass + 1) % 2) * cap);
    this.device.queue.writeBuffer(this.push, 0, push.buffer);
    this.pushCapacity = cap;
  }

  // Renders one frame of everything visible with `camera` ({width, height, fx, fy, cx, cy,
  // worldToCamera: 12 numbers}) into the canvas. Returns false when there was nothing to draw.
  render(camera, background = [1, 1, 1]) {
    if (this.lost) throw new RendererError(`the GPU device was lost: ${this.lost}`);
    const d = this.device;
    const total = this.layoutCloud();
    if (total === 0) return false;
    const w = camera.width, h = camera.height;
    const tilesX = Math.ceil(w / TILE), tilesY = Math.ceil(h / TILE);
    if (tilesX * tilesY > 65536) throw new RendererError(`${w}x${h} needs more than 65536 tiles (4096x4096 at most)`);
    const before = this.cap.gaussians;
    this.ensure(total, Math.max(this.cap.pairs, total * 4), tilesX * tilesY, w * h);
    this.rasterGroups();
    if (this.layoutDirty || this.avatarGroupsStale || before !== this.cap.gaussians) {
      const enc = d.createCommandEncoder();
      enc.clearBuffer(this.buffers.cloud);
      if (this.scene) enc.copyBufferToBuffer(this.scene.buffer, 0, this.buffers.cloud, 0, this.scene.n * DECODED_BYTES);
      d.queue.submit([enc.finish()]);
      for (const a of this.avatars.values()) {
        this.avatarGroups(a);
        a.shown = false;
      }
      this.layoutDirty = false;
      this.avatarGroupsStale = false;
    }
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
    // Per-frame inputs: FK on the CPU (double), θ, the skin matrices — only for avatars whose pose
    // changed since their last decode (the decoded slice of the cloud stays otherwise).
    const quads = this.raster === 'quads';
    for (const a of this.avatars.values()) {
      if (!a.pose || !a.visible) continue;
      if (a.decodedPose === a.pose && a.shown) continue;
      const f = a.frameData;
      for (let i = 0; i < THETA_SIZE; i++) f[i] = a.pose[6 + i];
      forwardKinematics(a.pose, a.parents, a.jointRest, f.subarray(FRAME_SKIN));
      d.queue.writeBuffer(a.frame, 0, f);
      a.dirty = true;
    }
    const m = camera.worldToCamera;
    const sortPasses = quads ? QUAD_KEY_BITS / 8 : 6;
    writeRasterParams(this.paramsView, {
      rotation: [0, 1, 2, 4, 5, 6, 8, 9, 10].map((i) => m[i]), translation: [m[3], m[7], m[11]],
      fx: camera.fx, fy: camera.fy, cx: camera.cx, cy: camera.cy,
      lim_x: FRUSTUM_CLAMP * 0.5 * w / Math.fround(camera.fx), lim_y: FRUSTUM_CLAMP * 0.5 * h / Math.fround(camera.fy),
      width: w, height: h, tiles_x: tilesX, tiles_y: tilesY, num_gaussians: total, pair_capacity: this.cap.pairs,
      background, quads: quads ? 1 : 0, key_bits: quads ? QUAD_KEY_BITS : 32, sorted_half: (sortPasses % 2) * this.cap.pairs,
    });
    d.queue.writeBuffer(this.buffers.params, 0, this.paramsView.buffer);
    d.queue.writeBuffer(this.buffers.counters, COUNTERS_DEPTH, this.depthReset);
    this.writePush();

    const g = this.groups;
    const enc = d.createCommandEncoder({ label: 'frame' });
    const stage = (i) => (this.timestamps ? { timestampWrites: { querySet: this.querySet, beginningOfPassWriteIndex: 2 * i, endOfPassWriteIndex: 2 * i + 1 } } : {});
    let pass = enc.beginComputePass({ label: 'decode', ...stage(0) });
    const hidden = [];
    for (const a of this.avatars.values()) {
      const c = a.counts;
      if (!a.pose || !a.visible) {
        if (a.shown !== false) hidden.push(a);
        a.shown = false;
        continue;
      }
      a.shown = true;
      if (!a.dirty) continue;
      a.dirty = false;
      a.decodedPose = a.pose;
      const dispatch = [c.G, Math.ceil(c.Ns / PASSES.decode_nodes.workgroup[0]), Math.ceil(c.N / PASSES.decode_gaussians.workgroup[0])];
      Object.keys(DECODE_PASSES).forEach((name, i) => {
        pass.setPipeline(a.pipelines[name]);
        pass.setBindGroup(0, a.groups[name]);
        pass.dispatchWorkgroups(dispatch[i]);
      });
    }
    pass.end();
    // An avatar without a pose (no frame yet, or hidden) leaves zero records: culled.
    for (const a of hidden) enc.clearBuffer(this.buffers.cloud, a.base * DECODED_BYTES, a.counts.N * DECODED_BYTES);
    if (!quads) enc.clearBuffer(this.buffers.ranges, 0, tilesX * tilesY * 8);
    const run = (pp, name, groups, pushSlot = -1) => {
      pp.setPipeline(this.pipelines[name]);
      pp.setBindGroup(0, g[name]);
      if (pushSlot >= 0) pp.setBindGroup(1, this.pushGroup, [pushSlot * PUSH_STRIDE]);
      if (groups === 'indirect') pp.dispatchWorkgroupsIndirect(this.buffers.counters, COUNTERS_DISPATCH);
      else if (groups === 'scan') pp.dispatchWorkgroupsIndirect(this.buffers.counters, COUNTERS_SCAN_DISPATCH);
      else pp.dispatchWorkgroups(groups);
    };
    const gaussianGroups = Math.ceil(total / GROUP);
    const scan = (pp, slot) => {
      const blocks = slot === 0 ? Math.ceil(total / SCAN_BLOCK) : 'scan';
      run(pp, 'scan_blocks', blocks, slot);
      run(pp, 'scan_sums', 1, slot);
      run(pp, 'scan_add', blocks, slot);
    };
    pass = enc.beginComputePass({ label: 'project', ...stage(1) });
    run(pass, 'project', gaussianGroups);
    scan(pass, 0);
    run(pass, 'pairs', 1);
    run(pass, 'emit', gaussianGroups);
    pass.end();
    pass = enc.beginComputePass({ label: 'sort', ...stage(2) });
    for (let r = 0; r < sortPasses; r++) {
      const slot = (quads ? 7 : 1) + r;
      run(pass, 'radix_hist', 'indirect', slot);
      scan(pass, slot);
      run(pass, 'radix_scatter', 'indirect', slot);
    }
    pass.end();
    const view = this.context.getCurrentTexture().createView();
    if (quads) {
      // One instanced quad per visible splat, back to front, into the RGBA16F target cleared to
      // (0, 0, 0, 0); then that target over the background onto the canvas.
      const target = this.ensureQuadTarget(w, h);
      const qp = enc.beginRenderPass({ label: 'quad splats', ...stage(3),
        colorAttachments: [{ view: target.view, loadOp: 'clear', storeOp: 'store', clearValue: [0, 0, 0, 0] }] });
      qp.setPipeline(this.quadPipeline);
      qp.setBindGroup(0, g.quad);
      qp.drawIndirect(this.buffers.counters, COUNTERS_DRAW);
      qp.end();
      const rp = enc.beginRenderPass({ label: 'present', colorAttachments: [{ view, loadOp: 'clear', storeOp: 'store', clearValue: [0, 0, 0, 1] }] });
      rp.setPipeline(this.presentQuads);
      rp.setBindGroup(0, target.present);
      rp.draw(3);
      rp.end();
    } else {
      pass = enc.beginComputePass({ label: 'raster', ...stage(3) });
      run(pass, 'ranges', 'indirect');
      pass.setPipeline(this.pipelines.raster);
      pass.setBindGroup(0, g.raster);
      pass.dispatchWorkgroups(tilesX, tilesY);
      pass.end();
      const rp = enc.beginRenderPass({ label: 'present', colorAttachments: [{ view, loadOp: 'clear', storeOp: 'store', clearValue: [0, 0, 0, 1] }] });
      rp.setPipeline(this.present);
      rp.setBindGroup(0, g.present);
      rp.draw(3);
      rp.end();
    }
    // Counters (pair overflow) and timestamps come back asynchronously; a busy readback is skipped.
    const slot = this.countersRead.find((s) => !s.busy);
    if (slot) enc.copyBufferToBuffer(this.buffers.counters, 0, slot.buffer, 0, COUNTERS_BYTES);
    const measure = this.timestamps && !this.queryBusy;
    if (measure) {
      enc.resolveQuerySet(this.querySet, 0, 2 * STAGES.length, this.queryResolve, 0);
      enc.copyBufferToBuffer(this.queryResolve, 0, this.queryRead, 0, 16 * STAGES.length);
    }
    d.queue.submit([enc.finish()]);
    if (slot) {
      slot.busy = true;
      slot.buffer.mapAsync(GPUMapMode.READ).then(() => {
        const cnt = new Uint32Array(slot.buffer.getMappedRange().slice(0));
        slot.buffer.unmap();
        slot.busy = false;
        this.pairs = cnt[offsetOf(Counters, 'num_pairs') / 4];
        if (cnt[offsetOf(Counters, 'overflow') / 4]) this.overflowed = this.pairs;
      }, () => { slot.busy = false; });
    }
    if (measure) {
      this.queryBusy = true;
      this.queryRead.mapAsync(GPUMapMode.READ).then(() => {
        const t = new BigUint64Array(this.queryRead.getMappedRange().slice(0));
        this.queryRead.unmap();
        this.queryBusy = false;
        const ms = {};
        STAGES.forEach((s, i) => { ms[s] = Number(t[2 * i + 1] - t[2 * i]) / 1e6; });
        ms.total = Number(t[2 * STAGES.length - 1] - t[0]) / 1e6;
        this.timings = ms;
      }, () => { this.queryBusy = false; });
    }
    // Grow the pair buffers after an overflow; the next frame is complete.
    if (this.overflowed) {
      this.ensure(total, this.overflowed + (this.overflowed >> 2), tilesX * tilesY, w * h);
      this.overflowed = 0;
      return 'overflow';
    }
    return true;
  }

  // Renders until the pair buffers were big enough for the whole frame; the canvas then shows it.
  async renderComplete(camera, background = [1, 1, 1]) {
    for (let attempt = 0; attempt < 4; attempt++) {
      this.render(camera, background);
      await this.device.queue.onSubmittedWorkDone();
      await this.settle();
      if (!this.overflowed && this.pairs <= this.cap.pairs) return;
      this.ensure(this.cap.gaussians, this.pairs + (this.pairs >> 2), this.cap.tiles, this.cap.pixels);
      this.overflowed = 0;
    }
  }

  // Waits for the pending counter readbacks.
  async settle() {
    for (let i = 0; i < 100 && this.countersRead.some((s) => s.busy); i++) await new Promise((r) => setTimeout(r, 1));
  }
}
