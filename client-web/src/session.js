// A live session over WebSocket (DESIGN.md §7): one binary frame per ClientMessage/ServerMessage,
// join, ping/pong clock-offset estimation, publishing, and reconnection with backoff (the caller
// keeps its models; a new Welcome brings the room state back).
import { create, fromBinary, toBinary } from '@bufbuild/protobuf';
import {
  ClientMessageSchema, DisconnectReason, ErrorCode, JoinSchema, PingSchema, PoseCoding, PoseFrameSchema, ServerMessageSchema,
} from '../gen/splatcast/session_pb.js';

const nowUs = () => BigInt(Math.round((performance.timeOrigin + performance.now()) * 1000));
export const clientTimeUs = () => Number(nowUs());

// Errors that reconnecting cannot fix: the session stops and says why.
const FATAL = new Set([ErrorCode.ERROR_PERMISSION_DENIED, ErrorCode.ERROR_INVALID_ROOM, ErrorCode.ERROR_UNKNOWN_ROOM, ErrorCode.ERROR_UNKNOWN_AVATAR,
  ErrorCode.ERROR_ALREADY_JOINED, ErrorCode.ERROR_ROOM_FULL]);

export class Session extends EventTarget {
  // opts: { url (ws://host/v1/session), room, identity, displayName, avatarId, noSubscribe, token,
  //         poseCoding ('delta', the default, or 'f16') }
  constructor(opts) {
    super();
    this.opts = opts;
    this.state = 'idle';
    this.attempt = 0;
    this.offsetUs = 0;          // server clock − client clock, from the best (lowest-RTT) recent ping
    this.rttMs = NaN;
    this.samples = [];
    this.bytesIn = 0;
    this.framesIn = 0;
    this.deltasSkipped = 0;     // delta frames that came without their reference (see pose_coding.js)
    this.reconnects = 0;
    this.closed = false;
    this.sequence = 0n;
  }

  emit(type, detail) { this.dispatchEvent(new CustomEvent(type, { detail })); }

  start() {
    this.closed = false;
    this.connect();
  }

  stop() {
    this.closed = true;
    clearTimeout(this.retryTimer);
    clearInterval(this.pingTimer);
    if (this.ws) this.ws.close(1000, 'bye');
    this.setState('closed');
  }

  setState(s, why = '') {
    this.state = s;
    this.emit('state', { state: s, why, attempt: this.attempt });
  }

  connect() {
    const u = new URL(this.opts.url);
    // The room in the URL too, as a hint: a load balancer can hash on it and keep a room on one
    // node. The server checks the room at Join, whose refusal says why.
    if (this.opts.room) u.searchParams.set('room', this.opts.room);
    if (this.opts.token) u.searchParams.set('token', this.opts.token);
    this.setState(this.attempt ? 'reconnecting' : 'connecting');
    const ws = new WebSocket(u.href);
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    let opened = false;
    ws.onopen = () => {
      opened = true;
      const join = create(JoinSchema, { room: this.opts.room, identity: this.opts.identity || '', displayName: this.opts.displayName || '',
        avatarId: this.opts.avatarId || '', noSubscribe: !!this.opts.noSubscribe, acceptBatches: true,
        poseCoding: this.opts.poseCoding === 'f16' ? PoseCoding.F16 : PoseCoding.DELTA });
      this.send({ case: 'join', value: join });
      this.ping();
      this.pingTimer = setInterval(() => this.ping(), 1000);
    };
    ws.onmessage = (e) => {
      this.bytesIn += e.data.byteLength;
      let msg;
      try {
        msg = fromBinary(ServerMessageSchema, new Uint8Array(e.data));
      } catch (err) {
        this.emit('problem', { message: `the server sent a message that is not a ServerMessage: ${err.message}` });
        return;
      }
      // Messages the server had due together come as one batch (we said we accept them).
      if (msg.body.case === 'batch') {
        for (const inner of msg.body.value.messages) this.handle(inner.body);
      } else {
        this.handle(msg.body);
      }
    };
    ws.onclose = async (e) => {
      clearInterval(this.pingTimer);
      if (this.ws !== ws) return;
      this.ws = null;
      if (this.closed) return;
      // A refused handshake (401/403) looks like any failed connection to a page (browsers hide
      // the status): when the server's HTTP side answers ready, it was a refusal, not an outage.
      if (!opened && (await this.serverIsUp())) {
        this.fatal('the server refused the session: the access token is missing, invalid, expired or not for this room, or this page\'s Origin is not allowed');
        return;
      }
      if (this.fatalMessage) return;
      this.emit('disconnected', { code: e.code, reason: e.reason });
      this.scheduleRetry(this.disconnectReason || e.reason || `connection closed (code ${e.code})`);
      this.disconnectReason = '';
    };
    ws.onerror = () => {};   // onclose follows with the details a browser exposes
  }

  async serverIsUp() {
    try {
      const u = new URL(this.opts.url);
      u.protocol = u.protocol === 'wss:' ? 'https:' : 'http:';
      u.pathname = '/readyz';
      u.search = '';
      return (await fetch(u.href, { cache: 'no-store' })).ok;
    } catch {
      return false;
    }
  }

  fatal(message) {
    this.fatalMessage = message;
    this.closed = true;
    clearTimeout(this.retryTimer);
    clearInterval(this.pingTimer);
    if (this.ws) this.ws.close(1000);
    this.setState('refused', message);
  }

  scheduleRetry(why) {
    this.attempt++;
    this.reconnects++;
    const delay = Math.min(10000, 250 * 2 ** Math.min(this.attempt - 1, 6)) * (0.75 + 0.5 * Math.random());
    this.setState('waiting', `${why}; retrying in ${(delay / 1000).toFixed(1)} s (attempt ${this.attempt})`);
    this.retryTimer = setTimeout(() => this.connect(), delay);
  }

  handle(body) {
    switch (body.case) {
      case 'welcome':
        this.attempt = 0;
        this.participantId = body.value.participantId;
        this.setState('live');
        this.emit('welcome', body.value);
        for (const f of body.value.latestFrames) this.frame(f);
        break;
      case 'participantJoined': this.emit('joined', body.value.participant); break;
      case 'participantLeft': this.emit('left', body.value); break;
      case 'avatarsChanged': this.emit('avatars', body.value.avatars); break;
      case 'frame': this.frame(body.value); break;
      case 'pong': this.pong(body.value); break;
      case 'error': {
        const { code, message } = body.value;
        const text = `${ErrorCode[code] ?? code}: ${message}`;
        if (FATAL.has(code)) this.fatal(`the server refused: ${text}`);
        else this.emit('problem', { message: text });
        break;
      }
      case 'disconnect':
        // Said before the server closes us (shutting down, too slow, replaced): the retry reason.
        this.disconnectReason = `the server disconnected us: ${DisconnectReason[body.value.reason] ?? body.value.reason} ${body.value.message}`.trim();
        break;
      default: break;
    }
  }

  frame(f) {
    this.framesIn++;
    this.emit('frame', f);
  }

  send(body) {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return false;
    const bytes = toBinary(ClientMessageSchema, create(ClientMessageSchema, { body }));
    this.ws.send(bytes);
    return true;
  }

  ping() { this.send({ case: 'ping', value: create(PingSchema, { clientTimeUs: nowUs() }) }); }

  // offset = server − client at the midpoint of the round trip; keep the lowest-RTT of the last 16.
  pong(p) {
    const t1 = Number(nowUs()), t0 = Number(p.clientTimeUs), ts = Number(p.serverTimeUs);
    const rtt = t1 - t0;
    this.samples.push({ rtt, offset: ts - (t0 + rtt / 2) });
    if (this.samples.length > 16) this.samples.shift();
    const best = this.samples.reduce((a, b) => (b.rtt < a.rtt ? b : a));
    this.offsetUs = best.offset;
    this.rttMs = rtt / 1000;
  }

  // Publishes one pose (79 numbers, already packed by pose.js encodePose) with the capture time now.
  publish(poseBytes, captureUs = nowUs()) {
    this.sequence++;
    return this.send({ case: 'frame', value: create(PoseFrameSchema, { sequence: this.sequence, captureTimeUs: BigInt(captureUs), pose: poseBytes }) });
  }
}
