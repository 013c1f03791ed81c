// JSON control messages: the same rules as proto/src/text.cpp. Decoders validate and return a
// canonical object (known fields only, fixed key order, absent optionals omitted) so that
// JSON.stringify(decoded) is a valid message again. Decoders never throw.
import type { PoseMessage, Quat, Vec3 } from './binary';
import { isIdentifier } from './token';
import {
  CLIENT_TEXT_TYPES, DEVICE_NAMES, ERROR_CODES, JOINT_COUNT, JOINT_NAMES, JOINT_PARENTS,
  MAX_AVATAR_BYTES, MAX_AVATARS_PER_FRAME, MAX_CLIENT_MESSAGE_BYTES, MAX_ERROR_MESSAGE_BYTES, MAX_HEIGHT_M,
  MAX_MASS_KG, MAX_NAME_BYTES,
  MAX_POSITION_ABS_M, MAX_REST_OFFSET_ABS_M, MAX_SERVER_MESSAGE_BYTES, MAX_TICK_RATE_HZ,
  MAX_TOKEN_BYTES, MIN_HEIGHT_M, MIN_MASS_KG, MIN_TICK_RATE_HZ, PROTOCOL_VERSION,
  SERVER_TEXT_TYPES, SEXES, UNIT_QUATERNION_TOLERANCE, type DecodeError, type ErrorCode,
  type Result,
} from './wire';

export type Sex = (typeof SEXES)[number];
export interface BodyProfile { sex: Sex; mass_kg: number; height_m?: number }
/** `avatar`: the model the user shows (a URL or a model's name), display only; optional. */
export interface JoinMessage {
  type: 'join'; version: number; room: string; name: string; token?: string;
  profile: BodyProfile; avatar?: string;
}
/** The proportions of the humanoid the user wears, fractions of its stature (protocol.md §3). */
export interface Proportions {
  eye_height: number; chin_height: number; neck_height: number; shoulder_height: number;
  hip_height: number; knee_height: number; ankle_height: number; shoulder_width: number;
  hip_width: number; upper_arm_length: number; forearm_length: number; hand_length: number;
  foot_length: number; eye_forward: number; upper_trunk_share: number; middle_trunk_share: number;
}
/** Every key of Proportions, in canonical (wire) order. */
export const PROPORTION_FIELDS = [
  'eye_height', 'chin_height', 'neck_height', 'shoulder_height', 'hip_height', 'knee_height',
  'ankle_height', 'shoulder_width', 'hip_width', 'upper_arm_length', 'forearm_length', 'hand_length',
  'foot_length', 'eye_forward', 'upper_trunk_share', 'middle_trunk_share',
] as const satisfies readonly (keyof Proportions)[];
export interface CalibrateMessage {
  type: 'calibrate'; sex?: Sex; mass_kg?: number; height_m?: number; proportions?: Proportions;
}
export interface LeaveMessage { type: 'leave' }
export interface PingMessage { type: 'ping'; t: number }
export type ClientMessage = JoinMessage | CalibrateMessage | LeaveMessage | PoseMessage | PingMessage;

export interface Bone { name: string; parent: number; offset: Vec3 }
/** `eyes`: the headset's point relative to the head joint, in the head's frame (m); optional.
 *  `avatar`: the model its join named, relayed; optional. */
export interface AvatarInfo {
  id: number;
  name: string;
  profile: BodyProfile;
  skeleton: Bone[];
  eyes?: Vec3;
  avatar?: string;
}
export interface WelcomeMessage {
  type: 'welcome'; version: number; avatar_id: number; room: string; tick_rate_hz: number;
  t: number; avatars: AvatarInfo[];
}
export interface AvatarJoinedMessage { type: 'avatar_joined'; avatar: AvatarInfo }
export interface AvatarUpdatedMessage { type: 'avatar_updated'; avatar: AvatarInfo }
export interface AvatarLeftMessage { type: 'avatar_left'; id: number }
export interface ErrorMessage { type: 'error'; code: ErrorCode; message: string }
export interface PongMessage { type: 'pong'; t: number; server_t: number }
export type ServerMessage = WelcomeMessage | AvatarJoinedMessage | AvatarUpdatedMessage
  | AvatarLeftMessage | ErrorMessage | PongMessage;

const CLIENT_TYPES: readonly string[] = CLIENT_TEXT_TYPES;
const SERVER_TYPES: readonly string[] = SERVER_TEXT_TYPES;

type Json = unknown;
type Obj = Record<string, Json>;

/** Thrown inside the decoders only, caught at their entry points. */
class Refusal { constructor(readonly error: DecodeError) {} }
const refuse = (e: DecodeError): never => { throw new Refusal(e); };

const isObject = (v: Json): v is Obj => typeof v === 'object' && v !== null && !Array.isArray(v);
const utf8Length = (s: string) => new TextEncoder().encode(s).length;

function hasNonFinite(v: Json): boolean {
  if (typeof v === 'number') return !Number.isFinite(v);
  if (Array.isArray(v)) return v.some(hasNonFinite);
  if (isObject(v)) return Object.values(v).some(hasNonFinite);
  return false;
}

function present(o: Obj, key: string): boolean {
  return Object.prototype.hasOwnProperty.call(o, key);
}

function num(o: Obj, key: string): number {
  if (!present(o, key)) refuse('missing_field');
  const v = o[key];
  if (typeof v !== 'number') refuse('wrong_field_type');
  return v as number;
}

function uint(o: Obj, key: string, max: number): number {
  if (!present(o, key)) refuse('missing_field');
  const v = o[key];
  if (typeof v !== 'number') refuse('wrong_field_type');
  const n = v as number;
  if (!Number.isInteger(n)) refuse('wrong_field_type');
  if (n < 0 || n > max) refuse('out_of_range');
  return n;
}

function str(o: Obj, key: string): string {
  if (!present(o, key)) refuse('missing_field');
  const v = o[key];
  if (typeof v !== 'string') refuse('wrong_field_type');
  return v as string;
}

const absent = (o: Obj, key: string) => !present(o, key) || o[key] === null;

function optNumber(o: Obj, key: string, lo: number, hi: number): number | undefined {
  if (absent(o, key)) return undefined;
  const v = num(o, key);
  if (v < lo || v > hi) refuse('out_of_range');
  return v;
}

function numbers(o: Obj, key: string, n: number): number[] {
  if (!present(o, key)) refuse('missing_field');
  const v = o[key];
  if (!Array.isArray(v)) refuse('wrong_field_type');
  const a = v as Json[];
  if (a.length !== n) refuse('out_of_range');
  for (const e of a) if (typeof e !== 'number') refuse('wrong_field_type');
  return a as number[];
}

function vec3(o: Obj, key: string, limit: number): Vec3 {
  const a = numbers(o, key, 3);
  for (const c of a) if (Math.abs(c) > limit) refuse('out_of_range');
  return [a[0], a[1], a[2]];
}

function sex(s: string): Sex {
  if (!(SEXES as readonly string[]).includes(s)) refuse('out_of_range');
  return s as Sex;
}

const validName = (s: string) => s.length > 0 && utf8Length(s) <= MAX_NAME_BYTES;
// 1–MAX_AVATAR_BYTES UTF-8 bytes, no control characters (C0 or DEL).
const validAvatar = (s: string) => s.length > 0 && utf8Length(s) <= MAX_AVATAR_BYTES && !/[\u0000-\u001f\u007f]/.test(s);

/** The optional `avatar` (absent or null: none). */
function optAvatar(o: Obj): string | undefined {
  if (absent(o, 'avatar')) return undefined;
  const a = str(o, 'avatar');
  if (!validAvatar(a)) refuse('out_of_range');
  return a;
}

function profile(o: Obj): BodyProfile {
  if (!present(o, 'profile')) refuse('missing_field');
  const p = o.profile;
  if (!isObject(p)) return refuse('wrong_field_type');
  const out: BodyProfile = { sex: sex(str(p, 'sex')), mass_kg: num(p, 'mass_kg') };
  if (out.mass_kg < MIN_MASS_KG || out.mass_kg > MAX_MASS_KG) refuse('out_of_range');
  const h = optNumber(p, 'height_m', MIN_HEIGHT_M, MAX_HEIGHT_M);
  if (h !== undefined) out.height_m = h;
  return out;
}

function join(o: Obj): JoinMessage {
  const version = uint(o, 'version', 0xffffffff);
  if (version !== PROTOCOL_VERSION) refuse('bad_version');
  const room = str(o, 'room');
  if (!isIdentifier(room)) refuse('out_of_range');
  const name = str(o, 'name');
  if (!validName(name)) refuse('out_of_range');
  let token: string | undefined;
  if (!absent(o, 'token')) {
    token = str(o, 'token');
    if (utf8Length(token) > MAX_TOKEN_BYTES) refuse('out_of_range');
  }
  const av = optAvatar(o);
  const prof = profile(o);
  return {
    type: 'join', version, room, name, ...(token !== undefined ? { token } : {}), profile: prof,
    ...(av !== undefined ? { avatar: av } : {}),
  };
}

function calibrate(o: Obj): CalibrateMessage {
  const m: CalibrateMessage = { type: 'calibrate' };
  if (!absent(o, 'sex')) m.sex = sex(str(o, 'sex'));
  const mass = optNumber(o, 'mass_kg', MIN_MASS_KG, MAX_MASS_KG);
  if (mass !== undefined) m.mass_kg = mass;
  const h = optNumber(o, 'height_m', MIN_HEIGHT_M, MAX_HEIGHT_M);
  if (h !== undefined) m.height_m = h;
  if (!absent(o, 'proportions')) {
    const p = o.proportions;
    if (!isObject(p)) return refuse('wrong_field_type');
    const out = {} as Proportions;
    for (const k of PROPORTION_FIELDS) {
      const v = num(p, k);
      if (v < 0 || v > 1) refuse('out_of_range');
      out[k] = v;
    }
    if (!validProportions(out)) refuse('out_of_range');
    m.proportions = out;
  }
  return m;
}

/** The protocol's rule for proportions (§3): all in [0, 1], positive lengths, heights in order. */
export function validProportions(p: Proportions): boolean {
  for (const k of PROPORTION_FIELDS) if (!Number.isFinite(p[k]) || p[k] < 0 || p[k] > 1) return false;
  const positive = p.ankle_height > 0 && p.shoulder_width > 0 && p.hip_width > 0
    && p.upper_arm_length > 0 && p.forearm_length > 0 && p.hand_length > 0 && p.foot_length > 0;
  const ordered = p.ankle_height < p.knee_height && p.knee_height < p.hip_height
    && p.hip_height < p.shoulder_height && p.shoulder_height <= p.neck_height
    && p.neck_height < p.chin_height && p.chin_height < p.eye_height;
  return positive && ordered && p.upper_trunk_share + p.middle_trunk_share < 1;
}

function pose(o: Obj): PoseMessage {
  const seq = uint(o, 'seq', 0xffffffff);
  const t = num(o, 't');
  if (t < 0) refuse('out_of_range');
  const m: PoseMessage = { type: 'pose', seq, t };
  for (const name of DEVICE_NAMES) {
    if (absent(o, name)) continue;
    const d = o[name];
    if (!isObject(d)) return refuse('wrong_field_type');
    const p = vec3(d, 'p', MAX_POSITION_ABS_M);
    const q = numbers(d, 'q', 4);
    const norm = Math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (Math.abs(norm - 1) > UNIT_QUATERNION_TOLERANCE) refuse('non_unit_quaternion');
    m[name] = { p, q: [q[0], q[1], q[2], q[3]] as Quat };
  }
  return m;
}

function avatar(a: Json): AvatarInfo {
  if (!isObject(a)) return refuse('wrong_field_type');
  const id = uint(a, 'id', 0xffff);
  if (id === 0) refuse('out_of_range');
  const name = str(a, 'name');
  if (!validName(name)) refuse('out_of_range');
  const prof = profile(a);
  if (!present(a, 'skeleton')) refuse('missing_field');
  const sk = a.skeleton;
  if (!Array.isArray(sk)) return refuse('wrong_field_type');
  if (sk.length !== JOINT_COUNT) refuse('out_of_range');
  const skeleton: Bone[] = sk.map((bone: Json, i: number) => {
    if (!isObject(bone)) return refuse('wrong_field_type');
    const boneName = str(bone, 'name');
    if (boneName !== JOINT_NAMES[i]) refuse('out_of_range');
    if (!present(bone, 'parent')) refuse('missing_field');
    const parent = bone.parent;
    if (typeof parent !== 'number' || !Number.isInteger(parent)) return refuse('wrong_field_type');
    if (parent !== JOINT_PARENTS[i]) refuse('out_of_range');
    return { name: boneName, parent, offset: vec3(bone, 'offset', MAX_REST_OFFSET_ABS_M) };
  });
  const info: AvatarInfo = { id, name, profile: prof, skeleton };
  if (present(a, 'eyes')) info.eyes = vec3(a, 'eyes', MAX_REST_OFFSET_ABS_M);
  const av = optAvatar(a);
  if (av !== undefined) info.avatar = av;
  return info;
}

function avatarField(o: Obj): AvatarInfo {
  if (!present(o, 'avatar')) refuse('missing_field');
  return avatar(o.avatar);
}

function welcome(o: Obj): WelcomeMessage {
  const version = uint(o, 'version', 0xffffffff);
  if (version !== PROTOCOL_VERSION) refuse('bad_version');
  const avatarId = uint(o, 'avatar_id', 0xffff);
  if (avatarId === 0) refuse('out_of_range');
  const room = str(o, 'room');
  if (!isIdentifier(room)) refuse('out_of_range');
  const tick = uint(o, 'tick_rate_hz', 0xffffffff);
  if (tick < MIN_TICK_RATE_HZ || tick > MAX_TICK_RATE_HZ) refuse('out_of_range');
  const t = num(o, 't');
  if (t < 0) refuse('out_of_range');
  if (!present(o, 'avatars')) refuse('missing_field');
  const list = o.avatars;
  if (!Array.isArray(list)) return refuse('wrong_field_type');
  if (list.length > MAX_AVATARS_PER_FRAME) refuse('out_of_range');
  return {
    type: 'welcome', version, avatar_id: avatarId, room, tick_rate_hz: tick, t,
    avatars: list.map(avatar),
  };
}

function serverBody(type: string, o: Obj): ServerMessage {
  switch (type) {
    case 'welcome': return welcome(o);
    case 'avatar_joined': return { type: 'avatar_joined', avatar: avatarField(o) };
    case 'avatar_updated': return { type: 'avatar_updated', avatar: avatarField(o) };
    case 'avatar_left': {
      const id = uint(o, 'id', 0xffff);
      if (id === 0) refuse('out_of_range');
      return { type: 'avatar_left', id };
    }
    case 'error': {
      const code = str(o, 'code');
      if (!(ERROR_CODES as readonly string[]).includes(code)) refuse('out_of_range');
      const message = str(o, 'message');
      if (utf8Length(message) > MAX_ERROR_MESSAGE_BYTES) refuse('out_of_range');
      return { type: 'error', code: code as ErrorCode, message };
    }
    default: {
      const t = num(o, 't');
      return { type: 'pong', t, server_t: num(o, 'server_t') };
    }
  }
}

function clientBody(type: string, o: Obj): ClientMessage {
  switch (type) {
    case 'join': return join(o);
    case 'calibrate': return calibrate(o);
    case 'leave': return { type: 'leave' };
    case 'pose': return pose(o);
    default: return { type: 'ping', t: num(o, 't') };
  }
}

function decode<T>(input: string | Uint8Array, limit: number, mine: readonly string[],
  theirs: readonly string[], body: (type: string, o: Obj) => T): Result<T> {
  try {
    let text: string;
    if (typeof input === 'string') {
      if (utf8Length(input) > limit) return { ok: false, error: 'oversized' };
      text = input;
    } else {
      if (input.length > limit) return { ok: false, error: 'oversized' };
      try {
        text = new TextDecoder('utf-8', { fatal: true }).decode(input);
      } catch {
        return { ok: false, error: 'bad_json' };
      }
    }
    let doc: Json;
    try {
      doc = JSON.parse(text);
    } catch {
      return { ok: false, error: 'bad_json' };
    }
    // 1e999 parses to Infinity here but is a parse error for nlohmann-json: refuse it the same.
    if (!isObject(doc) || hasNonFinite(doc)) return { ok: false, error: 'bad_json' };
    const type = str(doc, 'type');
    if (theirs.includes(type)) return { ok: false, error: 'unexpected_type' };
    if (!mine.includes(type)) return { ok: false, error: 'unknown_type' };
    return { ok: true, value: body(type, doc) };
  } catch (e) {
    if (e instanceof Refusal) return { ok: false, error: e.error };
    throw e;
  }
}

/** Client → server messages (what the server decodes). */
export function decodeClientText(input: string | Uint8Array): Result<ClientMessage> {
  return decode(input, MAX_CLIENT_MESSAGE_BYTES, CLIENT_TYPES, SERVER_TYPES, clientBody);
}

/** Server → client messages (what a client decodes). */
export function decodeServerText(input: string | Uint8Array): Result<ServerMessage> {
  return decode(input, MAX_SERVER_MESSAGE_BYTES, SERVER_TYPES, CLIENT_TYPES, serverBody);
}

/** Encodes any message object in the canonical shapes above. */
export function encodeText(message: ClientMessage | ServerMessage): string {
  return JSON.stringify(message);
}

/** Builds a join message with the fields in canonical order. */
export function makeJoin(room: string, name: string, prof: BodyProfile, token?: string, avatar?: string): JoinMessage {
  return {
    type: 'join', version: PROTOCOL_VERSION, room, name, ...(token !== undefined ? { token } : {}),
    profile: prof, ...(avatar !== undefined ? { avatar } : {}),
  };
}
