// Model download by content id: the Cache API first (a reload downloads nothing), else a streamed
// GET with progress; the SHA-256 of the bytes must equal the content id before anything is cached
// or parsed as the model (a prefix may be shown as a preview meanwhile: onPartial). A download cut
// off midway resumes where it stopped (a Range request tied to the ETag by If-Range), so nothing
// is downloaded twice. SubtleCrypto where the page is a secure context, else sha256.js.
import { sha256Hex } from './sha256.js';

export class VerifyError extends Error {}

const CACHE = 'splatcast-models-v1';
export const MAX_MODEL_BYTES = 256 * 1024 * 1024;   // the loader's default cap (DESIGN §6)

async function digest(buffer) {
  if (globalThis.crypto?.subtle) {
    const h = new Uint8Array(await crypto.subtle.digest('SHA-256', buffer));
    return [...h].map((b) => b.toString(16).padStart(2, '0')).join('');
  }
  return sha256Hex(new Uint8Array(buffer));
}

async function openCache() {
  try {
    return globalThis.caches ? await caches.open(CACHE) : null;
  } catch {
    return null;   // storage disabled (private mode, opaque origin): fall back to the HTTP cache
  }
}

// Statistics the stats overlay and the tests read.
export const fetchStats = { downloads: 0, downloadedBytes: 0, cacheHits: 0, rejected: 0, resumes: 0 };

export const MAX_RESUMES = 3;

// avatar: AvatarInfo { contentId, sizeBytes, url }. onProgress(received, total). onPartial(bytes,
// received, total): the bytes so far (a Uint8Array whose first `received` bytes have arrived), not
// verified — for a preview only. token: the access token a server with tokens wants for model
// downloads (sent as "Authorization: Bearer"). Returns the verified ArrayBuffer.
export async function fetchModel(avatar, { origin = location.origin, onProgress = () => {}, onPartial = () => {}, token = '' } = {}) {
  const id = avatar.contentId;
  if (!/^[0-9a-f]{64}$/.test(id)) throw new VerifyError(`model: '${id}' is not a SHA-256 content id`);
  const size = Number(avatar.sizeBytes);
  if (size > MAX_MODEL_BYTES) throw new VerifyError(`model ${id.slice(0, 12)}: ${size} bytes exceeds the limit of ${MAX_MODEL_BYTES}`);
  const url = new URL(avatar.url || `/v1/models/${id}`, origin).href;
  const cache = await openCache();
  if (cache) {
    const hit = await cache.match(url);
    if (hit) {
      const buffer = await hit.arrayBuffer();
      if ((await digest(buffer)) === id) {
        fetchStats.cacheHits++;
        onProgress(buffer.byteLength, buffer.byteLength);
        return buffer;
      }
      await cache.delete(url);   // a damaged entry: fetch it again
    }
  }
  const headers = token ? { Authorization: `Bearer ${token}` } : {};
  const res = await fetch(url, { headers });
  if (!res.ok) throw new Error(`model ${id.slice(0, 12)}: HTTP ${res.status} from ${url}`);
  // The size the room announced is the one expected; a download that ends short of it (cut off,
  // or cut short by a proxy) continues from where it stopped.
  const announced = Number(res.headers.get('content-length')) || 0;
  const total = size > 0 ? size : announced;
  if (total > MAX_MODEL_BYTES) throw new VerifyError(`model ${id.slice(0, 12)}: ${total} bytes exceeds the limit of ${MAX_MODEL_BYTES}`);
  if (announced > total) throw new VerifyError(`model ${id.slice(0, 12)}: the server sends ${announced} bytes where the room announced ${total}`);
  const etag = res.headers.get('etag');
  const bytes = new Uint8Array(total);
  let received = 0;
  let reader = res.body.getReader();
  // The rest of the same version from byte `received` (If-Range: a changed file comes whole, as 200).
  const rest = async () => {
    const more = await fetch(url, { headers: { ...headers, Range: `bytes=${received}-`, 'If-Range': etag } });
    const from = more.status === 206 ? Number(/^bytes (\d+)-/.exec(more.headers.get('content-range') || '')?.[1]) : 0;
    if (!(more.status === 206 || more.status === 200) || (more.status === 206 && from !== received)) {
      throw new Error(`model ${id.slice(0, 12)}: resuming at byte ${received} got HTTP ${more.status} ${more.headers.get('content-range') || ''}`);
    }
    if (more.status === 200) received = 0;   // another version: start over (its hash will say which)
    return more.body.getReader();
  };
  // Gives up after MAX_RESUMES continuations in a row that brought nothing.
  for (let idle = 0, resumedAt = -1; ;) {
    let chunk = null, error = null;
    try {
      chunk = await reader.read();
    } catch (e) {
      error = e;
    }
    if (error || chunk.done) {
      if (received >= total) break;
      idle = received > resumedAt ? 0 : idle + 1;
      if (!etag || idle >= MAX_RESUMES) {
        if (error) throw new Error(`model ${id.slice(0, 12)}: the download broke off at ${received} of ${total} bytes (${error.message})`);
        break;   // short: the verification below says so
      }
      // A range answer also ends at the server's per-response limit (16 MiB): the next one follows.
      fetchStats.resumes++;
      resumedAt = received;
      reader = await rest();
      continue;
    }
    const { value } = chunk;
    if (received + value.length > bytes.length) {
      await reader.cancel();
      throw new VerifyError(`model ${id.slice(0, 12)}: the server sent more than the ${bytes.length} bytes it announced`);
    }
    bytes.set(value, received);
    received += value.length;
    onProgress(received, total);
    onPartial(bytes, received, total);
  }
  fetchStats.downloads++;
  fetchStats.downloadedBytes += received;
  const buffer = bytes.buffer.slice(0, received);
  const got = await digest(buffer);
  if (got !== id) {
    fetchStats.rejected++;
    throw new VerifyError(`model ${id.slice(0, 12)}… failed verification: its SHA-256 is ${got.slice(0, 12)}… (${received} bytes). It was not cached or used.`);
  }
  if (cache) {
    try {
      await cache.put(url, new Response(buffer, { headers: { 'content-type': 'application/octet-stream', 'content-length': String(received) } }));
    } catch (e) {
      console.warn('model cache: could not store', id, e);
    }
  }
  return buffer;
}
