// The fixed-point pose coding of PoseFrame.coded (docs/pose-coding.md), the viewer's side: key
// frames and deltas, one PoseStreamDecoder per stream. The twin of protocol/src/pose_coding.cpp.
import { decodePose, POSE_SIZE } from './pose.js';

const ROOT_STEP = 1 / 4096;
const ANGLE_STEP = (2 * Math.PI) / 5120;
const EXPRESSION_STEP = 1 / 256;
const EXPRESSION = 69;
const KIND_KEY = 1;
const KIND_DELTA = 2;
const MAX_DELTA_BITS = 15;

const stepOf = (i) => (i < 3 ? ROOT_STEP : i < EXPRESSION ? ANGLE_STEP : EXPRESSION_STEP);
const boundOf = (i) => (i < 3 ? 4096000 : i < EXPRESSION ? 5120 : 2560);
const keyBitsOf = (i) => (i < 3 ? 24 : i < EXPRESSION ? 14 : 13);
export const KEY_FRAME_BYTES = 1 + Math.ceil((3 * 24 + 66 * 14 + 10 * 13) / 8);
// The delta's groups, one width each: the root, the 22 joints, the expression.
const GROUPS = [[0, 3], ...Array.from({ length: 22 }, (_, j) => [3 + 3 * j, 3]), [EXPRESSION, 10]];

// Bits least significant first.
class BitReader {
  constructor(bytes, start) {
    this.bytes = bytes;
    this.pos = 8 * start;
  }

  get(bits) {
    if (this.pos + bits > 8 * this.bytes.length) return -1;
    let v = 0;
    for (let b = 0; b < bits; b++, this.pos++) {
      if ((this.bytes[this.pos >> 3] >> (this.pos & 7)) & 1) v += 2 ** b;
    }
    return v;
  }

  cleanEnd() {
    if (Math.ceil(this.pos / 8) !== this.bytes.length) return false;
    for (let p = this.pos; p < 8 * this.bytes.length; p++) if ((this.bytes[p >> 3] >> (p & 7)) & 1) return false;
    return true;
  }
}

export class PoseStreamDecoder {
  constructor() {
    this.hasReference = false;
    this.sequence = 0n;
    this.captureTimeUs = 0n;    // of the frame just decoded (a delta carries it as a difference)
    this.fixed = new Int32Array(POSE_SIZE);
  }

  // A PoseFrame (protobuf-es object) -> Float64Array(79), or null for a delta whose reference
  // this decoder lacks (the server sends a key frame next). Throws on a malformed frame, the
  // state unchanged.
  decode(frame) {
    const coded = frame.coded;
    if (!coded || coded.length === 0) {
      const pose = decodePose(frame.pose);
      this.hasReference = false;   // an f16 frame is never a delta's reference
      this.sequence = BigInt(frame.sequence);
      this.captureTimeUs = BigInt(frame.captureTimeUs);
      return pose;
    }
    if (frame.pose && frame.pose.length) throw new Error('frame: both pose and coded are set');
    const sequence = BigInt(frame.sequence);
    const fixed = new Int32Array(POSE_SIZE);
    let captureTimeUs = BigInt(frame.captureTimeUs);
    if (coded[0] === KIND_KEY) {
      if (coded.length !== KEY_FRAME_BYTES) throw new Error(`frame.coded: a key frame of ${coded.length} bytes (need ${KEY_FRAME_BYTES})`);
      const bits = new BitReader(coded, 1);
      for (let i = 0; i < POSE_SIZE; i++) {
        const w = keyBitsOf(i);
        const v = bits.get(w);
        fixed[i] = v >= 2 ** (w - 1) ? v - 2 ** w : v;
      }
      if (!bits.cleanEnd()) throw new Error("frame.coded: a key frame's padding bits are not zero");
    } else if (coded[0] === KIND_DELTA) {
      let pos = 1;
      const varint = (what) => {
        let v = 0n;
        for (let shift = 0n; ; shift += 7n) {
          if (pos >= coded.length || shift >= 70n) throw new Error(`frame.coded: a delta without ${what}`);
          const byte = coded[pos++];
          v |= BigInt(byte & 0x7f) << shift;
          if (!(byte & 0x80)) return BigInt.asUintN(64, v);
        }
      };
      const gap = varint('a valid reference gap');
      if (gap === 0n || gap > sequence) throw new Error('frame.coded: a delta without a valid reference gap');
      const step = varint('its capture time step');
      const stepUs = step & 1n ? -(step >> 1n) - 1n : step >> 1n;
      const bits = new BitReader(coded, pos);
      for (const [first, count] of GROUPS) {
        const width = bits.get(4);
        if (width < 0 || width > MAX_DELTA_BITS) throw new Error(`frame.coded: delta group at parameter ${first} truncated or too wide`);
        for (let i = first; i < first + count; i++) {
          const z = bits.get(width);
          if (z < 0) throw new Error(`frame.coded: delta truncated at parameter ${i}`);
          fixed[i] = z % 2 ? -(z + 1) / 2 : z / 2;
        }
      }
      if (!bits.cleanEnd()) throw new Error('frame.coded: bytes or bits left over after the delta');
      if (!this.hasReference || this.sequence !== sequence - gap) return null;
      for (let i = 0; i < POSE_SIZE; i++) fixed[i] += this.fixed[i];
      captureTimeUs = BigInt.asIntN(64, this.captureTimeUs + stepUs);
    } else {
      throw new Error(`frame.coded: unknown kind ${coded[0]} (1 key, 2 delta)`);
    }
    for (let i = 0; i < POSE_SIZE; i++) {
      if (Math.abs(fixed[i]) > boundOf(i)) throw new Error(`frame.coded: parameter ${i} is ${fixed[i]} steps (at most ±${boundOf(i)})`);
    }
    this.fixed = fixed;
    this.hasReference = true;
    this.sequence = sequence;
    this.captureTimeUs = captureTimeUs;
    const pose = new Float64Array(POSE_SIZE);
    for (let i = 0; i < POSE_SIZE; i++) pose[i] = fixed[i] * stepOf(i);
    return pose;
  }
}
