// A per-stream jitter buffer: frames are placed on the local clock by their capture timestamps
// (spacing exactly as captured) shifted by the stream's smallest observed transit (arrival −
// capture over the last two seconds, so a clock skew between publisher and viewer cancels out),
// then played out a small fixed delay behind real time, interpolating between the two frames
// around the playout instant (slerp for rotations). Late frames (older than the one playing) are
// dropped; with nothing newer the last pose is held, never extrapolated.
import { interpolatePose } from './pose.js';

export class JitterBuffer {
  constructor(delayMs = 50, capacity = 64) {
    this.delayUs = delayMs * 1000;
    this.capacity = capacity;
    this.frames = [];            // { seq, captureUs, pose }, ascending by seq
    this.transits = [];          // { atUs, transitUs }
    this.late = 0;
    this.received = 0;
    this.lastSeq = -1n;
    this.gaps = 0;
  }

  // nowUs: local clock (µs) at arrival.
  push(seq, captureUs, pose, nowUs) {
    this.received++;
    if (seq <= this.lastSeq) {
      this.late++;
      return;
    }
    if (this.lastSeq >= 0n && seq > this.lastSeq + 1n) this.gaps += Number(seq - this.lastSeq - 1n);
    this.lastSeq = seq;
    this.transits.push({ atUs: nowUs, transitUs: nowUs - captureUs });
    while (this.transits.length > 1 && this.transits[0].atUs < nowUs - 2e6) this.transits.shift();
    this.frames.push({ seq, captureUs, pose });
    if (this.frames.length > this.capacity) this.frames.shift();
  }

  transitUs() { return this.transits.reduce((m, t) => Math.min(m, t.transitUs), Infinity); }

  // The pose to show at local time nowUs, or null before the first frame.
  sample(nowUs) {
    const f = this.frames;
    if (!f.length) return null;
    const target = nowUs - this.delayUs - this.transitUs();   // on the capture clock
    // Drop frames that can no longer be needed (keep one before the target).
    while (f.length > 2 && f[1].captureUs <= target) f.shift();
    if (target <= f[0].captureUs || f.length === 1) return f[0].pose;
    const a = f[0], b = f[1];
    const t = Math.min(1, (target - a.captureUs) / Math.max(1, b.captureUs - a.captureUs));
    return interpolatePose(a.pose, b.pose, t);
  }

  // How far behind the newest frame playout runs (µs): the buffering the viewer sees.
  bufferedUs(nowUs) {
    if (!this.frames.length) return 0;
    return this.frames[this.frames.length - 1].captureUs - (nowUs - this.delayUs - this.transitUs());
  }
}
