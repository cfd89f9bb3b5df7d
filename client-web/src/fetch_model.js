// Model download by content id: the Cache API first (a reload downloads nothing), else a streamed
// GET with progress; the SHA-256 of the bytes must equal the content id before anything is cached
// or parsed. SubtleCrypto where the page is a secure context, else sha256.js.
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
export const fetchStats = { downloads: 0, downloadedBytes: 0, cacheHits: 0, rejected: 0 };

// avatar: AvatarInfo { contentId, sizeBytes, url }. onProgress(received, total). token: the access
// token a server with tokens wants for model downloads (sent as "Authorization: Bearer").
// Returns the verified ArrayBuffer.
export async function fetchModel(avatar, { origin = location.origin, onProgress = () => {}, token = '' } = {}) {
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
  const res = await fetch(url, token ? { headers: { Authorization: `Bearer ${token}` } } : {});
  if (!res.ok) throw new Error(`model ${id.slice(0, 12)}: HTTP ${res.status} from ${url}`);
  const total = Number(res.headers.get('content-length')) || size;
  if (total > MAX_MODEL_BYTES) throw new VerifyError(`model ${id.slice(0, 12)}: ${total} bytes exceeds the limit of ${MAX_MODEL_BYTES}`);
  const bytes = new Uint8Array(total);
  let received = 0;
  const reader = res.body.getReader();
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    if (received + value.length > bytes.length) {
      await reader.cancel();
      throw new VerifyError(`model ${id.slice(0, 12)}: the server sent more than the ${bytes.length} bytes it announced`);
    }
    bytes.set(value, received);
    received += value.length;
    onProgress(received, total);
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
