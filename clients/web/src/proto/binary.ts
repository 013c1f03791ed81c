// Binary codecs: client → server pose (type 1) and server → client frame (type 2).
// Byte-for-byte the same as proto/src/binary.cpp; layouts in docs/protocol.md.
import {
  AVATAR_BASE_BYTES, BinaryType, DEVICE_NAMES, FRAME_HEADER_BYTES, JOINT_COUNT,
  MAX_AVATARS_PER_FRAME, MAX_CLIENT_MESSAGE_BYTES, MAX_POSITION_ABS_M, MAX_SERVER_MESSAGE_BYTES,
  POSE_BINARY_BYTES, PROTOCOL_VERSION, ROTATION_BITS, ROTATION_COMPONENT_BITS,
  UNIT_QUATERNION_TOLERANCE, type DecodeError, type Result,
} from './wire';

export type Vec3 = [number, number, number];
/** x, y, z, w */
export type Quat = [number, number, number, number];
export interface DevicePose { p: Vec3; q: Quat }
/** The pose, in the shape of its JSON form: absent devices are invalid. */
export interface PoseMessage {
  type: 'pose';
  seq: number;
  t: number;
  hmd?: DevicePose;
  left?: DevicePose;
  right?: DevicePose;
}
export interface AvatarState {
  id: number;
  last_seq: number;
  root: Vec3;
  /** Local rotations (parent space); joint 0 (hips) in world space. */
  rotations: Quat[];
  /** [left, right]: 0 planted, 1 stepping, 2 resetting */
  feet: [number, number];
  step_progress?: [number, number];
  com?: Vec3;
  cop?: Vec3;
}
export interface Frame { type: 'frame'; tick: number; t: number; avatars: AvatarState[] }

const SQRT_HALF = 0.7071067811865476;
const CODE_MAX = 510;
const MAX_MM = 32000;

const fail = (error: DecodeError): { ok: false; error: DecodeError } => ({ ok: false, error });

function asView(bytes: Uint8Array): DataView {
  return new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
}

export function peekBinaryType(bytes: Uint8Array): Result<number> {
  if (bytes.length < 2) return fail('truncated');
  if (bytes[0] !== PROTOCOL_VERSION) return fail('bad_version');
  if (bytes[1] !== BinaryType.Pose && bytes[1] !== BinaryType.Frame) return fail('unknown_type');
  return { ok: true, value: bytes[1] };
}

function checkPosition(p: number[]): DecodeError | null {
  for (const c of p) if (!Number.isFinite(c)) return 'not_finite';
  for (const c of p) if (Math.abs(c) > MAX_POSITION_ABS_M) return 'out_of_range';
  return null;
}

function checkUnitQuat(q: number[]): DecodeError | null {
  for (const c of q) if (!Number.isFinite(c)) return 'not_finite';
  const norm = Math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (Math.abs(norm - 1) > UNIT_QUATERNION_TOLERANCE) return 'non_unit_quaternion';
  return null;
}

// ---- Pose ----

export function decodePoseBinary(bytes: Uint8Array): Result<PoseMessage> {
  if (bytes.length > MAX_CLIENT_MESSAGE_BYTES) return fail('oversized');
  const peek = peekBinaryType(bytes);
  if (!peek.ok) return peek;
  if (peek.value !== BinaryType.Pose) return fail('unexpected_type');
  if (bytes.length < POSE_BINARY_BYTES) return fail('truncated');
  if (bytes.length > POSE_BINARY_BYTES) return fail('trailing_bytes');
  const v = asView(bytes);
  const mask = bytes[2];
  if (bytes[3] !== 0) return fail('out_of_range');
  if ((mask & ~0x07) !== 0) return fail('out_of_range');
  const seq = v.getUint32(4, true);
  const t = v.getFloat64(8, true);
  if (!Number.isFinite(t)) return fail('not_finite');
  if (t < 0) return fail('out_of_range');
  const pose: PoseMessage = { type: 'pose', seq, t };
  for (let i = 0; i < 3; ++i) {
    if (!((mask >> i) & 1)) continue;
    const o = 16 + 28 * i;
    const p: Vec3 = [v.getFloat32(o, true), v.getFloat32(o + 4, true), v.getFloat32(o + 8, true)];
    const q: Quat = [v.getFloat32(o + 12, true), v.getFloat32(o + 16, true),
      v.getFloat32(o + 20, true), v.getFloat32(o + 24, true)];
    const e = checkPosition(p) ?? checkUnitQuat(q);
    if (e) return fail(e);
    pose[DEVICE_NAMES[i]] = { p, q };
  }
  return { ok: true, value: pose };
}

/** Encodes a pose (100 bytes). Throws on invalid values: validate before sending. */
export function encodePoseBinary(pose: PoseMessage): Uint8Array {
  const out = new Uint8Array(POSE_BINARY_BYTES);
  const v = asView(out);
  out[0] = PROTOCOL_VERSION;
  out[1] = BinaryType.Pose;
  if (!(pose.seq >= 0 && pose.seq <= 0xffffffff && Number.isInteger(pose.seq))) {
    throw new RangeError('seq');
  }
  if (!Number.isFinite(pose.t) || pose.t < 0) throw new RangeError('t');
  v.setUint32(4, pose.seq, true);
  v.setFloat64(8, pose.t, true);
  let mask = 0;
  DEVICE_NAMES.forEach((name, i) => {
    const d = pose[name];
    // An invalid device is sent as zero position and identity orientation (as in C++).
    if (!d) {
      v.setFloat32(16 + 28 * i + 24, 1, true);
      return;
    }
    const e = checkPosition(d.p) ?? checkUnitQuat(d.q);
    if (e) throw new RangeError(`${name}: ${e}`);
    mask |= 1 << i;
    const o = 16 + 28 * i;
    d.p.forEach((c, k) => v.setFloat32(o + 4 * k, c, true));
    d.q.forEach((c, k) => v.setFloat32(o + 12 + 4 * k, c, true));
  });
  out[2] = mask;
  return out;
}

// ---- Rotations: smallest three ----

export function quantizeRotation(q: readonly number[]): number {
  const c = [q[0], q[1], q[2], q[3]];
  const norm = Math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
  let largest = 0;
  for (let i = 0; i < 4; ++i) {
    c[i] = c[i] / norm;
    if (Math.abs(c[i]) > Math.abs(c[largest])) largest = i;
  }
  const sign = c[largest] < 0 ? -1 : 1;
  let code = largest * 2 ** (3 * ROTATION_COMPONENT_BITS);
  let shift = 2 * ROTATION_COMPONENT_BITS;
  for (let i = 0; i < 4; ++i) {
    if (i === largest) continue;
    const scaled = sign * c[i] * 255 / SQRT_HALF;
    const value = Math.min(CODE_MAX, Math.max(0, Math.floor(scaled + 0.5) + 255));
    code += value * 2 ** shift;
    shift -= ROTATION_COMPONENT_BITS;
  }
  return code;
}

export function dequantizeRotation(code: number): Result<Quat> {
  const largest = Math.floor(code / 2 ** 27) & 3;
  const c = [0, 0, 0, 0];
  let shift = 18;
  let sum = 0;
  for (let i = 0; i < 4; ++i) {
    if (i === largest) continue;
    const v = Math.floor(code / 2 ** shift) & 511;
    shift -= 9;
    if (v > CODE_MAX) return fail('out_of_range');
    c[i] = (v - 255) * SQRT_HALF / 255;
    sum = sum + c[i] * c[i];
  }
  if (sum > 1) return fail('non_unit_quaternion');
  c[largest] = Math.sqrt(1 - sum);
  return { ok: true, value: [c[0], c[1], c[2], c[3]] };
}

// ---- Bit streams (least-significant bit first) ----

class BitReader {
  private bit = 0;
  constructor(private readonly bytes: Uint8Array, public pos: number) {}
  bits(count: number): number {
    let value = 0;
    for (let i = 0; i < count; ++i) {
      if (this.pos >= this.bytes.length) throw new Error('truncated');
      if ((this.bytes[this.pos] >> this.bit) & 1) value += 2 ** i;
      if (++this.bit === 8) { this.bit = 0; this.pos++; }
    }
    return value;
  }
  /** Skips padding, which must be zero. Returns false otherwise. */
  align(): boolean {
    if (this.bit === 0) return true;
    const rest = this.bytes[this.pos] >> this.bit;
    this.bit = 0;
    this.pos++;
    return rest === 0;
  }
}

class BitWriter {
  private bit = 0;
  constructor(private readonly bytes: Uint8Array, public pos: number) {}
  bits(value: number, count: number): void {
    for (let i = 0; i < count; ++i) {
      if (Math.floor(value / 2 ** i) & 1) this.bytes[this.pos] |= 1 << this.bit;
      if (++this.bit === 8) { this.bit = 0; this.pos++; }
    }
  }
  align(): void {
    if (this.bit !== 0) { this.bit = 0; this.pos++; }
  }
}

// ---- Frame ----

export function measureAvatar(a: AvatarState): number {
  return AVATAR_BASE_BYTES + (a.step_progress ? 2 : 0) + (a.com ? 12 : 0);
}

export function decodeFrame(bytes: Uint8Array): Result<Frame> {
  if (bytes.length > MAX_SERVER_MESSAGE_BYTES) return fail('oversized');
  const peek = peekBinaryType(bytes);
  if (!peek.ok) return peek;
  if (peek.value !== BinaryType.Frame) return fail('unexpected_type');
  if (bytes.length < FRAME_HEADER_BYTES) return fail('truncated');
  const v = asView(bytes);
  const count = v.getUint16(2, true);
  const tick = v.getUint32(4, true);
  const t = v.getFloat64(8, true);
  if (!Number.isFinite(t)) return fail('not_finite');
  if (t < 0) return fail('out_of_range');
  if (count > MAX_AVATARS_PER_FRAME) return fail('out_of_range');
  if (bytes.length - FRAME_HEADER_BYTES < count * AVATAR_BASE_BYTES) return fail('truncated');
  const avatars: AvatarState[] = [];
  let pos = FRAME_HEADER_BYTES;
  const need = (n: number) => pos + n <= bytes.length;
  const mm = (at: number) => v.getInt16(at, true);
  for (let k = 0; k < count; ++k) {
    if (!need(13)) return fail('truncated');
    const id = v.getUint16(pos, true);
    const lastSeq = v.getUint32(pos + 2, true);
    const flags = bytes[pos + 6];
    const root = [mm(pos + 7), mm(pos + 9), mm(pos + 11)];
    pos += 13;
    if (!need(80)) return fail('truncated');
    const reader = new BitReader(bytes, pos);
    const codes: number[] = [];
    for (let j = 0; j < JOINT_COUNT; ++j) codes.push(reader.bits(ROTATION_BITS));
    if (!reader.align()) return fail('out_of_range');
    pos = reader.pos;
    const progressRaw: number[] = [];
    if (flags & 0x10) {
      if (!need(2)) return fail('truncated');
      progressRaw.push(bytes[pos], bytes[pos + 1]);
      pos += 2;
    }
    const debugRaw: number[] = [];
    if (flags & 0x20) {
      if (!need(12)) return fail('truncated');
      for (let i = 0; i < 6; ++i) debugRaw.push(mm(pos + 2 * i));
      pos += 12;
    }
    // Same check order as the C++ decoder.
    if (id === 0) return fail('out_of_range');
    if (flags & 0xc0) return fail('out_of_range');
    const left = flags & 3;
    const right = (flags >> 2) & 3;
    if (left > 2 || right > 2) return fail('out_of_range');
    for (const c of root) if (c > MAX_MM || c < -MAX_MM) return fail('out_of_range');
    const rotations: Quat[] = [];
    for (const code of codes) {
      const r = dequantizeRotation(code);
      if (!r.ok) return r;
      rotations.push(r.value);
    }
    const a: AvatarState = {
      id, last_seq: lastSeq, root: root.map((c) => c / 1000) as Vec3, rotations,
      feet: [left, right],
    };
    if (flags & 0x10) a.step_progress = [progressRaw[0] / 255, progressRaw[1] / 255];
    if (flags & 0x20) {
      for (const c of debugRaw) if (c > MAX_MM || c < -MAX_MM) return fail('out_of_range');
      a.com = debugRaw.slice(0, 3).map((c) => c / 1000) as Vec3;
      a.cop = debugRaw.slice(3, 6).map((c) => c / 1000) as Vec3;
    }
    avatars.push(a);
  }
  if (pos !== bytes.length) return fail('trailing_bytes');
  return { ok: true, value: { type: 'frame', tick, t, avatars } };
}

function quantizeMm(x: number): number {
  if (!Number.isFinite(x) || Math.abs(x) > MAX_POSITION_ABS_M) throw new RangeError('position');
  return Math.floor(x * 1000 + 0.5);
}

/** Encodes a frame (servers, tools and tests). Throws on invalid values. */
export function encodeFrame(frame: Frame): Uint8Array {
  if (frame.avatars.length > MAX_AVATARS_PER_FRAME) throw new RangeError('too many avatars');
  let size = FRAME_HEADER_BYTES;
  for (const a of frame.avatars) size += measureAvatar(a);
  const out = new Uint8Array(size);
  const v = asView(out);
  out[0] = PROTOCOL_VERSION;
  out[1] = BinaryType.Frame;
  v.setUint16(2, frame.avatars.length, true);
  v.setUint32(4, frame.tick, true);
  v.setFloat64(8, frame.t, true);
  let pos = FRAME_HEADER_BYTES;
  for (const a of frame.avatars) {
    if (a.rotations.length !== JOINT_COUNT) throw new RangeError('rotations');
    v.setUint16(pos, a.id, true);
    v.setUint32(pos + 2, a.last_seq, true);
    let flags = a.feet[0] | (a.feet[1] << 2);
    if (a.step_progress) flags |= 0x10;
    if (a.com && a.cop) flags |= 0x20;
    out[pos + 6] = flags;
    a.root.forEach((c, i) => v.setInt16(pos + 7 + 2 * i, quantizeMm(c), true));
    const w = new BitWriter(out, pos + 13);
    for (const q of a.rotations) w.bits(quantizeRotation(q), ROTATION_BITS);
    w.align();
    pos = w.pos;
    if (a.step_progress) {
      for (const p of a.step_progress) {
        const c = p < 0 ? 0 : p > 1 ? 1 : p;
        out[pos++] = Math.floor(c * 255 + 0.5);
      }
    }
    if (a.com && a.cop) {
      [...a.com, ...a.cop].forEach((c) => { v.setInt16(pos, quantizeMm(c), true); pos += 2; });
    }
  }
  return out;
}
