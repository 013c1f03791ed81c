// The viewer's avatar under a headset: its head joint goes where the server says the eyes are
// relative to it (AvatarMeta.eyes), and the old fixed offset is only a fallback.
import { describe, expect, it } from 'vitest';
import { Color, Quaternion, Vector3 } from 'three';
import { AvatarView } from '../../src/scene/avatar_view';
import type { AvatarMeta, BodyState } from '../../src/body/types';
import { REST } from './fixtures';

const body: BodyState = {
  id: 1, lastSeq: 1, root: [0, 0.95, 0],
  rotations: Array.from({ length: 22 }, (_, i) => (i === 0 ? [0, 1, 0, 0] : [0, 0, 0, 1])),
  feet: [0, 0],
};
const hmd = { position: [0.2, 1.64, -0.3] as [number, number, number], orientation: [0, 0, 0, 1] as [number, number, number, number] };

// The head sphere sits (0, 0.085, 0.015) above the head joint in the head's frame (avatar_view.ts).
function headJointOf(view: AvatarView): Vector3 {
  const head = view.group.getObjectByName('head');
  if (!head) throw new Error('no head mesh');
  const q = new Quaternion(0, 1, 0, 0); // HMD identity -> head = 180° about +Y
  return head.position.clone().sub(new Vector3(0, 0.085, 0.015).applyQuaternion(q));
}

describe('AvatarView with a headset', () => {
  it('puts the head joint at HMD - R_head * eyes when the server sent the eyes', () => {
    const meta: AvatarMeta = { id: 1, name: 'me', profile: { sex: 'male', massKg: 80 }, restOffsets: REST, eyes: [0, 0.045, 0.096] };
    const view = new AvatarView(meta, new Color(0x3388ff), true);
    view.update(body, { head: hmd, hideHead: false });
    // R_head turns +Z to -Z: the eyes are 9.6 cm ahead (-Z in the world), so the joint is behind.
    const joint = headJointOf(view);
    expect(joint.x).toBeCloseTo(0.2, 5);
    expect(joint.y).toBeCloseTo(1.64 - 0.045, 5);
    expect(joint.z).toBeCloseTo(-0.3 + 0.096, 5);
  });

  it('falls back to the fixed offset for a server without eyes', () => {
    const meta: AvatarMeta = { id: 1, name: 'me', profile: { sex: 'male', massKg: 80 }, restOffsets: REST };
    const view = new AvatarView(meta, new Color(0x3388ff), true);
    view.update(body, { head: hmd, hideHead: false });
    const joint = headJointOf(view);
    expect(joint.y).toBeCloseTo(1.64 - 0.09, 5);
    expect(joint.z).toBeCloseTo(-0.3 + 0.07, 5);
  });
});
