// Binary codecs: client → server pose (type 1) and server → client frame (type 2).
// Byte-for-byte the same as proto/src/binary.cpp; layouts in docs/protocol.md. As in C++, each
// layout has one serialize function over a raw "wire" record that serves writing, reading and
// measuring (./stream.ts), so encode and decode cannot drift apart; converting between the wire
// record and the public message does the quantisation and validation.
import {
  AVATAR_BASE_BYTES, BinaryType, DEVICE_COUNT, DEVICE_NAMES, FRAME_FLAG_DEBUG,
  FRAME_FLAG_RESERVED, FRAME_FLAG_STEP_PROGRESS, FRAME_FOOT_STATE_BITS, FRAME_HEADER_BYTES,
  JOINT_COUNT, MAX_AVATARS_PER_FRAME, MAX_CLIENT_MESSAGE_BYTES, MAX_POSITION_ABS_M,
  MAX_POSITION_MM, MAX_SERVER_MESSAGE_BYTES, POSE_BINARY_BYTES, POSE_VALID_MASK_BITS,
  PROTOCOL_VERSION, ROTATION_BITS, ROTATION_CODE_CENTER, ROTATION_CODE_MAX,
  ROTATION_COMPONENT_BITS, ROTATION_INDEX_BITS, STEP_PROGRESS_CODE_MAX,
  UNIT_QUATERNION_TOLERANCE, type DecodeError, type Result,
} from './wire';
import { Measurer, Reader, type Stream, Writer } from './stream';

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
const FOOT_MASK = (1 << FRAME_FOOT_STATE_BITS) - 1;
const COMPONENT_MASK = (1 << ROTATION_COMPONENT_BITS) - 1;
const INDEX_MASK = (1 << ROTATION_INDEX_BITS) - 1;
/** f32 position x y z, then f32 orientation x y z w. */
const DEVICE_FLOATS = 7;

const fail = (error: DecodeError): { ok: false; error: DecodeError } => ({ ok: false, error });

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

// ---- Pose: type 1, 100 bytes ----
// 0 u8 version | 1 u8 type | 2 u8 valid_mask | 3 u8 reserved (0) | 4 u32 seq | 8 f64 client time
// 16 + 28·i: device i (hmd, left, right): f32 px py pz, f32 qx qy qz qw

interface WirePose {
  version: number;
  type: number;
  mask: number;
  reserved: number;
  seq: number;
  t: number;
  /** Per device: position x y z, orientation x y z w. */
  devices: number[][];
}

function blankPose(): WirePose {
  return {
    version: 0, type: 0, mask: 0, reserved: 0, seq: 0, t: 0,
    devices: DEVICE_NAMES.map(() => new Array<number>(DEVICE_FLOATS).fill(0)),
  };
}

function serializePose(s: Stream, w: WirePose): void {
  w.version = s.u8(w.version);
  w.type = s.u8(w.type);
  w.mask = s.u8(w.mask);
  w.reserved = s.u8(w.reserved);
  w.seq = s.u32(w.seq);
  w.t = s.f64(w.t);
  for (const d of w.devices) for (let k = 0; k < DEVICE_FLOATS; ++k) d[k] = s.f32(d[k]);
}

export function decodePoseBinary(bytes: Uint8Array): Result<PoseMessage> {
  if (bytes.length > MAX_CLIENT_MESSAGE_BYTES) return fail('oversized');
  const peek = peekBinaryType(bytes);
  if (!peek.ok) return peek;
  if (peek.value !== BinaryType.Pose) return fail('unexpected_type');
  if (bytes.length < POSE_BINARY_BYTES) return fail('truncated');
  if (bytes.length > POSE_BINARY_BYTES) return fail('trailing_bytes');
  const w = blankPose();
  const s = new Reader(bytes);
  serializePose(s, w);
  if (s.error) return fail(s.error);
  if (w.reserved !== 0) return fail('out_of_range');
  if ((w.mask & ~POSE_VALID_MASK_BITS) !== 0) return fail('out_of_range');
  if (!Number.isFinite(w.t)) return fail('not_finite');
  if (w.t < 0) return fail('out_of_range');
  const pose: PoseMessage = { type: 'pose', seq: w.seq, t: w.t };
  for (let i = 0; i < DEVICE_COUNT; ++i) {
    if (!((w.mask >> i) & 1)) continue;
    const d = w.devices[i];
    const p: Vec3 = [d[0], d[1], d[2]];
    const q: Quat = [d[3], d[4], d[5], d[6]];
    const e = checkPosition(p) ?? checkUnitQuat(q);
    if (e) return fail(e);
    pose[DEVICE_NAMES[i]] = { p, q };
  }
  return { ok: true, value: pose };
}

/** Encodes a pose (100 bytes). Throws on invalid values: validate before sending. */
export function encodePoseBinary(pose: PoseMessage): Uint8Array {
  if (!(pose.seq >= 0 && pose.seq <= 0xffffffff && Number.isInteger(pose.seq))) {
    throw new RangeError('seq');
  }
  if (!Number.isFinite(pose.t) || pose.t < 0) throw new RangeError('t');
  const w = blankPose();
  w.version = PROTOCOL_VERSION;
  w.type = BinaryType.Pose;
  w.seq = pose.seq;
  w.t = pose.t;
  DEVICE_NAMES.forEach((name, i) => {
    const d = pose[name];
    // An invalid device is sent as zero position and identity orientation (as in C++).
    if (!d) {
      w.devices[i][DEVICE_FLOATS - 1] = 1;
      return;
    }
    const e = checkPosition(d.p) ?? checkUnitQuat(d.q);
    if (e) throw new RangeError(`${name}: ${e}`);
    w.mask |= 1 << i;
    w.devices[i] = [...d.p, ...d.q];
  });
  const out = new Uint8Array(POSE_BINARY_BYTES);
  serializePose(new Writer(out), w);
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
    const scaled = sign * c[i] * ROTATION_CODE_CENTER / SQRT_HALF;
    const value = Math.min(ROTATION_CODE_MAX,
      Math.max(0, Math.floor(scaled + 0.5) + ROTATION_CODE_CENTER));
    code += value * 2 ** shift;
    shift -= ROTATION_COMPONENT_BITS;
  }
  return code;
}

export function dequantizeRotation(code: number): Result<Quat> {
  const largest = Math.floor(code / 2 ** (3 * ROTATION_COMPONENT_BITS)) & INDEX_MASK;
  const c = [0, 0, 0, 0];
  let shift = 2 * ROTATION_COMPONENT_BITS;
  let sum = 0;
  for (let i = 0; i < 4; ++i) {
    if (i === largest) continue;
    const v = Math.floor(code / 2 ** shift) & COMPONENT_MASK;
    shift -= ROTATION_COMPONENT_BITS;
    if (v > ROTATION_CODE_MAX) return fail('out_of_range');
    c[i] = (v - ROTATION_CODE_CENTER) * SQRT_HALF / ROTATION_CODE_CENTER;
    sum = sum + c[i] * c[i];
  }
  if (sum > 1) return fail('non_unit_quaternion');
  c[largest] = Math.sqrt(1 - sum);
  return { ok: true, value: [c[0], c[1], c[2], c[3]] };
}

// ---- Frame: type 2 ----
// Header (16): u8 version | u8 type | u16 avatar count | u32 tick | f64 server time
// Avatar: u16 id | u32 last seq | u8 flags | i16×3 root mm | 22 × 29-bit rotations, padded to a
//   byte (80) | [u8×2 step progress if flags bit 4] | [i16×3 COM mm, i16×3 COP mm if flags bit 5]
// flags: bits 0–1 left foot state, 2–3 right foot state, 4 step progress, 5 debug, 6–7 zero.

interface WireFrameHeader { version: number; type: number; count: number; tick: number; t: number }

function serializeFrameHeader(s: Stream, h: WireFrameHeader): void {
  h.version = s.u8(h.version);
  h.type = s.u8(h.type);
  h.count = s.u16(h.count);
  h.tick = s.u32(h.tick);
  h.t = s.f64(h.t);
}

interface WireAvatar {
  id: number;
  lastSeq: number;
  flags: number;
  rootMm: number[];
  rotations: number[];
  progress: number[];
  /** COM x y z, COP x y z, mm. */
  debugMm: number[];
}

function blankAvatar(): WireAvatar {
  return {
    id: 0, lastSeq: 0, flags: 0, rootMm: [0, 0, 0], rotations: new Array<number>(JOINT_COUNT).fill(0),
    progress: [0, 0], debugMm: [0, 0, 0, 0, 0, 0],
  };
}

function serializeAvatar(s: Stream, a: WireAvatar): void {
  a.id = s.u16(a.id);
  a.lastSeq = s.u32(a.lastSeq);
  a.flags = s.u8(a.flags);
  for (let i = 0; i < 3; ++i) a.rootMm[i] = s.i16(a.rootMm[i]);
  for (let j = 0; j < JOINT_COUNT; ++j) a.rotations[j] = s.bits(a.rotations[j], ROTATION_BITS);
  s.align();
  if (a.flags & FRAME_FLAG_STEP_PROGRESS) {
    for (let i = 0; i < 2; ++i) a.progress[i] = s.u8(a.progress[i]);
  }
  if (a.flags & FRAME_FLAG_DEBUG) {
    for (let i = 0; i < 6; ++i) a.debugMm[i] = s.i16(a.debugMm[i]);
  }
}

/** The flags an avatar is sent with (which optional parts follow, and the foot states). */
function avatarFlags(a: AvatarState): number {
  let flags = a.feet[0] | (a.feet[1] << FRAME_FOOT_STATE_BITS);
  if (a.step_progress) flags |= FRAME_FLAG_STEP_PROGRESS;
  if (a.com && a.cop) flags |= FRAME_FLAG_DEBUG;
  return flags;
}

export function measureAvatar(a: AvatarState): number {
  const w = blankAvatar();
  w.flags = avatarFlags(a);
  const s = new Measurer();
  serializeAvatar(s, w);
  return s.size;
}

function quantizeMm(x: number): number {
  if (!Number.isFinite(x) || Math.abs(x) > MAX_POSITION_ABS_M) throw new RangeError('position');
  return Math.floor(x * 1000 + 0.5);
}

function toWire(a: AvatarState): WireAvatar {
  if (a.rotations.length !== JOINT_COUNT) throw new RangeError('rotations');
  const w = blankAvatar();
  w.id = a.id;
  w.lastSeq = a.last_seq;
  w.flags = avatarFlags(a);
  w.rootMm = a.root.map(quantizeMm);
  w.rotations = a.rotations.map(quantizeRotation);
  if (a.step_progress) {
    w.progress = a.step_progress.map((p) => {
      const c = p < 0 ? 0 : p > 1 ? 1 : p;
      return Math.floor(c * STEP_PROGRESS_CODE_MAX + 0.5);
    });
  }
  if (a.com && a.cop) w.debugMm = [...a.com, ...a.cop].map(quantizeMm);
  return w;
}

const inMm = (c: number) => c <= MAX_POSITION_MM && c >= -MAX_POSITION_MM;

// Same check order as the C++ decoder (from_wire).
function fromWire(w: WireAvatar): Result<AvatarState> {
  if (w.id === 0) return fail('out_of_range');
  if (w.flags & FRAME_FLAG_RESERVED) return fail('out_of_range');
  const left = w.flags & FOOT_MASK;
  const right = (w.flags >> FRAME_FOOT_STATE_BITS) & FOOT_MASK;
  if (left > 2 || right > 2) return fail('out_of_range');
  if (!w.rootMm.every(inMm)) return fail('out_of_range');
  const rotations: Quat[] = [];
  for (const code of w.rotations) {
    const r = dequantizeRotation(code);
    if (!r.ok) return r;
    rotations.push(r.value);
  }
  const a: AvatarState = {
    id: w.id, last_seq: w.lastSeq, root: w.rootMm.map((c) => c / 1000) as Vec3, rotations,
    feet: [left, right],
  };
  if (w.flags & FRAME_FLAG_STEP_PROGRESS) {
    a.step_progress = [w.progress[0] / STEP_PROGRESS_CODE_MAX, w.progress[1] / STEP_PROGRESS_CODE_MAX];
  }
  if (w.flags & FRAME_FLAG_DEBUG) {
    if (!w.debugMm.every(inMm)) return fail('out_of_range');
    a.com = w.debugMm.slice(0, 3).map((c) => c / 1000) as Vec3;
    a.cop = w.debugMm.slice(3, 6).map((c) => c / 1000) as Vec3;
  }
  return { ok: true, value: a };
}

export function decodeFrame(bytes: Uint8Array): Result<Frame> {
  if (bytes.length > MAX_SERVER_MESSAGE_BYTES) return fail('oversized');
  const peek = peekBinaryType(bytes);
  if (!peek.ok) return peek;
  if (peek.value !== BinaryType.Frame) return fail('unexpected_type');
  if (bytes.length < FRAME_HEADER_BYTES) return fail('truncated');
  const s = new Reader(bytes);
  const h: WireFrameHeader = { version: 0, type: 0, count: 0, tick: 0, t: 0 };
  serializeFrameHeader(s, h);
  if (!Number.isFinite(h.t)) return fail('not_finite');
  if (h.t < 0) return fail('out_of_range');
  if (h.count > MAX_AVATARS_PER_FRAME) return fail('out_of_range');
  // Each avatar needs at least AVATAR_BASE_BYTES: refuse early instead of allocating for a lie.
  if (s.remaining < h.count * AVATAR_BASE_BYTES) return fail('truncated');
  const avatars: AvatarState[] = [];
  for (let k = 0; k < h.count; ++k) {
    const w = blankAvatar();
    serializeAvatar(s, w);
    if (s.error) return fail(s.error);
    const a = fromWire(w);
    if (!a.ok) return a;
    avatars.push(a.value);
  }
  if (s.remaining !== 0) return fail('trailing_bytes');
  return { ok: true, value: { type: 'frame', tick: h.tick, t: h.t, avatars } };
}

/** Encodes a frame (servers, tools and tests). Throws on invalid values. */
export function encodeFrame(frame: Frame): Uint8Array {
  if (frame.avatars.length > MAX_AVATARS_PER_FRAME) throw new RangeError('too many avatars');
  const h: WireFrameHeader = {
    version: PROTOCOL_VERSION, type: BinaryType.Frame, count: frame.avatars.length,
    tick: frame.tick, t: frame.t,
  };
  const wires = frame.avatars.map(toWire);
  const measure = new Measurer();
  serializeFrameHeader(measure, h);
  for (const w of wires) serializeAvatar(measure, w);
  const out = new Uint8Array(measure.size);
  const s = new Writer(out);
  serializeFrameHeader(s, h);
  for (const w of wires) serializeAvatar(s, w);
  return out;
}
