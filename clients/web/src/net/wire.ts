// Adapter between the proto codec (src/proto, the protocol's TypeScript implementation) and the
// viewer's own types (src/body/types.ts). No encoding or decoding logic of its own.
import * as proto from '../proto';
import type { AvatarMeta, BodyFrame, BodyState, Profile, TrackedPose, Vec3 } from '../body/types';

export const ENDPOINT_PATH = proto.ENDPOINT_PATH;
export const SUBPROTOCOL = proto.SUBPROTOCOL;
export const ROOM_QUERY_KEY = proto.ROOM_QUERY_KEY;
export const closeIsRetryable = proto.closeIsRetryable;

export type ServerEvent =
  | { type: 'welcome'; avatarId: number; room: string; tickRateHz: number; serverTimeS: number; avatars: AvatarMeta[] }
  | { type: 'avatar_joined' | 'avatar_updated'; avatar: AvatarMeta }
  | { type: 'avatar_left'; id: number }
  | { type: 'error'; code: string; message: string }
  | { type: 'pong'; clientTimeS: number; serverTimeS: number };

function toProfile(p: Profile): proto.BodyProfile {
  const out: proto.BodyProfile = { sex: p.sex, mass_kg: p.massKg };
  if (p.heightM !== undefined) out.height_m = p.heightM;
  return out;
}

function toMeta(a: proto.AvatarInfo): AvatarMeta {
  const profile: Profile = { sex: a.profile.sex, massKg: a.profile.mass_kg };
  if (a.profile.height_m !== undefined) profile.heightM = a.profile.height_m;
  const meta: AvatarMeta = { id: a.id, name: a.name, profile, restOffsets: a.skeleton.map((b) => [...b.offset] as Vec3) };
  if (a.eyes) meta.eyes = [...a.eyes] as Vec3;
  if (a.avatar !== undefined) meta.avatar = a.avatar;
  return meta;
}

export function encodeJoin(j: { room: string; name: string; profile: Profile; token?: string; avatar?: string }): string {
  return proto.encodeText(proto.makeJoin(j.room, j.name, toProfile(j.profile), j.token, j.avatar));
}

export function encodePing(clientTimeS: number): string {
  return proto.encodeText({ type: 'ping', t: clientTimeS });
}

export function encodeLeave(): string {
  return proto.encodeText({ type: 'leave' });
}

/** A calibrate: profile fields to replace, and the proportions of the model the user wears. */
export function encodeCalibrate(p: Partial<Profile>, proportions?: proto.Proportions): string {
  const m: proto.CalibrateMessage = { type: 'calibrate' };
  if (p.sex) m.sex = p.sex;
  if (p.massKg !== undefined) m.mass_kg = p.massKg;
  if (p.heightM !== undefined) m.height_m = p.heightM;
  if (proportions) {
    const ordered = {} as proto.Proportions; // canonical key order, whatever the caller's was
    for (const k of proto.PROPORTION_FIELDS) ordered[k] = proportions[k];
    m.proportions = ordered;
  }
  return proto.encodeText(m);
}

/** The binary pose (100 bytes), or null when a value is out of the protocol's range. */
export function encodePose(seq: number, pose: TrackedPose): Uint8Array | null {
  const m: proto.PoseMessage = { type: 'pose', seq, t: Math.max(0, pose.timeS) };
  if (pose.hmd) m.hmd = { p: pose.hmd.position, q: pose.hmd.orientation };
  if (pose.left) m.left = { p: pose.left.position, q: pose.left.orientation };
  if (pose.right) m.right = { p: pose.right.position, q: pose.right.orientation };
  try {
    return proto.encodePoseBinary(m);
  } catch {
    return null;
  }
}

export function decodeServerText(text: string): ServerEvent | null {
  const r = proto.decodeServerText(text);
  if (!r.ok) return null;
  const m = r.value;
  switch (m.type) {
    case 'welcome':
      return { type: 'welcome', avatarId: m.avatar_id, room: m.room, tickRateHz: m.tick_rate_hz, serverTimeS: m.t, avatars: m.avatars.map(toMeta) };
    case 'avatar_joined':
    case 'avatar_updated':
      return { type: m.type, avatar: toMeta(m.avatar) };
    case 'avatar_left':
      return { type: 'avatar_left', id: m.id };
    case 'error':
      return { type: 'error', code: m.code, message: m.message };
    case 'pong':
      return { type: 'pong', clientTimeS: m.t, serverTimeS: m.server_t };
  }
  return null;
}

function toBody(a: proto.AvatarState): BodyState {
  const b: BodyState = { id: a.id, lastSeq: a.last_seq, root: a.root, rotations: a.rotations, feet: a.feet };
  if (a.step_progress) b.stepProgress = a.step_progress;
  if (a.com) b.com = a.com;
  if (a.cop) b.cop = a.cop;
  return b;
}

export function decodeFrame(bytes: Uint8Array): BodyFrame | null {
  const r = proto.decodeFrame(bytes);
  if (!r.ok) return null;
  return { tick: r.value.tick, serverTimeS: r.value.t, bodies: r.value.avatars.map(toBody) };
}
