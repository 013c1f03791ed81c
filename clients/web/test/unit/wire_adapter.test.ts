// The viewer's adapter over the proto codec (src/net/wire.ts): what the viewer sends decodes as
// the protocol says, and what the server sends arrives in the viewer's types. (The codec's own
// tests against proto/vectors are the proto suite's.)
import { describe, expect, it } from 'vitest';
import * as proto from '../../src/proto';
import * as wire from '../../src/net/wire';
import { ScriptedPoseSource } from '../../src/pose/source';

describe('wire adapter', () => {
  it('encodes a join with the profile, height optional', () => {
    const r = proto.decodeClientText(wire.encodeJoin({ room: 'demo', name: 'Ada', profile: { sex: 'female', massKg: 61.5 } }));
    expect(r.ok).toBe(true);
    if (!r.ok || r.value.type !== 'join') throw new Error('not a join');
    expect(r.value.room).toBe('demo');
    expect(r.value.profile).toEqual({ sex: 'female', mass_kg: 61.5 });
    const h = proto.decodeClientText(wire.encodeJoin({ room: 'r', name: 'n', profile: { sex: 'male', massKg: 80, heightM: 1.8 } }));
    expect(h.ok && h.value.type === 'join' && h.value.profile.height_m).toBe(1.8);
  });

  it('encodes the avatar of a join and the proportions of a calibrate so the codec decodes them back', () => {
    const j = proto.decodeClientText(wire.encodeJoin({ room: 'r', name: 'n', profile: { sex: 'male', massKg: 80 }, avatar: 'https://x.example/a.vrm' }));
    expect(j.ok && j.value.type === 'join' && j.value.avatar).toBe('https://x.example/a.vrm');
    // Keys in any order go out in the canonical one.
    const p: proto.Proportions = {
      middle_trunk_share: 0.35, upper_trunk_share: 0.4, eye_forward: 0.05, foot_length: 0.15,
      hand_length: 0.11, forearm_length: 0.15, upper_arm_length: 0.19, hip_width: 0.2,
      shoulder_width: 0.25, ankle_height: 0.04, knee_height: 0.28, hip_height: 0.52,
      shoulder_height: 0.815, neck_height: 0.82, chin_height: 0.865, eye_height: 0.93,
    };
    const text = wire.encodeCalibrate({}, p);
    expect(Object.keys(JSON.parse(text).proportions)).toEqual([...proto.PROPORTION_FIELDS]);
    const c = proto.decodeClientText(text);
    expect(c.ok && c.value.type === 'calibrate' && c.value.proportions).toEqual(p);
    const bad = proto.decodeClientText(wire.encodeCalibrate({}, { ...p, knee_height: 0.6 }));
    expect(bad.ok ? 'decoded' : bad.error).toBe('out_of_range');
  });

  it('encodes a scripted pose as the 100-byte binary pose with all three devices valid', () => {
    const pose = new ScriptedPoseSource().poseAt(1.5, 12.25);
    const bytes = wire.encodePose(42, pose)!;
    expect(bytes.byteLength).toBe(100);
    const r = proto.decodePoseBinary(bytes);
    expect(r.ok).toBe(true);
    if (!r.ok) return;
    expect(r.value.seq).toBe(42);
    expect(r.value.t).toBe(12.25);
    expect(r.value.hmd!.p[1]).toBeCloseTo(pose.hmd!.position[1], 5);
    expect(r.value.right!.q[3]).toBeCloseTo(pose.right!.orientation[3], 6);
  });

  it('sends only the devices that are tracked, and refuses invalid ones instead of throwing', () => {
    const pose = new ScriptedPoseSource().poseAt(0);
    const r = proto.decodePoseBinary(wire.encodePose(1, { ...pose, left: null })!);
    expect(r.ok && r.value.left === undefined && r.value.hmd !== undefined).toBe(true);
    expect(wire.encodePose(2, { ...pose, hmd: { position: [0, 1, 0], orientation: [0, 0, 0, 2] } })).toBeNull();
    expect(wire.encodePose(3, { ...pose, hmd: { position: [99, 1, 0], orientation: [0, 0, 0, 1] } })).toBeNull();
  });

  it('decodes a frame into bodies (root, 22 rotations, feet, debug)', () => {
    const rotations = Array.from({ length: 22 }, () => [0, 0, 0, 1] as proto.Quat);
    rotations[0] = [0, 1, 0, 0]; // the 180° yaw of the hips
    const bytes = proto.encodeFrame({
      type: 'frame', tick: 120, t: 2,
      avatars: [
        { id: 3, last_seq: 77, root: [1, 0.95, -2], rotations, feet: [0, 1], step_progress: [0, 0.5] },
        { id: 9, last_seq: 0, root: [0, 1, 0], rotations, feet: [0, 0], com: [0, 0.9, 0], cop: [0, 0, 0.05] },
      ],
    });
    const f = wire.decodeFrame(bytes)!;
    expect(f.tick).toBe(120);
    expect(f.serverTimeS).toBe(2);
    expect(f.bodies.map((b) => b.id)).toEqual([3, 9]);
    const b = f.bodies[0];
    expect(b.lastSeq).toBe(77);
    expect(b.root).toEqual([1, 0.95, -2]);
    expect(b.rotations).toHaveLength(22);
    expect(Math.abs(b.rotations[0][1])).toBeCloseTo(1, 2);
    expect(b.feet).toEqual([0, 1]);
    expect(b.stepProgress![1]).toBeCloseTo(0.5, 2);
    expect(f.bodies[1].com).toEqual([0, 0.9, 0]);
    expect(wire.decodeFrame(bytes.subarray(0, 20))).toBeNull();
  });

  it('decodes the welcome into avatar metadata with rest offsets', () => {
    const skeleton = proto.JOINT_NAMES.map((name, i) => ({ name, parent: proto.JOINT_PARENTS[i], offset: [0, i === 0 ? 0.95 : 0.1, 0] as proto.Vec3 }));
    const text = JSON.stringify({
      type: 'welcome', version: 1, avatar_id: 2, room: 'demo', tick_rate_hz: 60, t: 1.5,
      avatars: [{ id: 2, name: 'me', profile: { sex: 'male', mass_kg: 80 }, skeleton }],
    });
    const m = wire.decodeServerText(text);
    expect(m?.type).toBe('welcome');
    if (m?.type !== 'welcome') return;
    expect(m.avatarId).toBe(2);
    expect(m.tickRateHz).toBe(60);
    expect(m.avatars[0].profile).toEqual({ sex: 'male', massKg: 80 });
    expect(m.avatars[0].restOffsets[0]).toEqual([0, 0.95, 0]);
    expect(m.avatars[0].eyes).toBeUndefined(); // a server that does not send them
    expect(wire.decodeServerText('{"type":"welcome"}')).toBeNull();
    expect(wire.decodeServerText(JSON.stringify({ type: 'pong', t: 3, server_t: 4 }))).toEqual({ type: 'pong', clientTimeS: 3, serverTimeS: 4 });
  });

  it('keeps the eyes of a calibrated avatar for placing its head under the headset', () => {
    const skeleton = proto.JOINT_NAMES.map((name, i) => ({ name, parent: proto.JOINT_PARENTS[i], offset: [0, i === 0 ? 0.95 : 0.1, 0] as proto.Vec3 }));
    const text = JSON.stringify({
      type: 'avatar_updated',
      avatar: { id: 4, name: 'ana', profile: { sex: 'female', mass_kg: 60 }, skeleton, eyes: [0, 0.045, 0.096] },
    });
    const m = wire.decodeServerText(text);
    expect(m?.type).toBe('avatar_updated');
    if (m?.type !== 'avatar_updated') return;
    expect(m.avatar.eyes).toEqual([0, 0.045, 0.096]);
  });
});
