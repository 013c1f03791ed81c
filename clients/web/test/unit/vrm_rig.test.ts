// The VRM retargeting (src/scene/vrm_rig.ts) on the generated mannequin in both VRM versions
// (clients/web/tools/make_mannequin.py): after posing, every segment of the skinned model points
// where the wire skeleton's does, although the test skeleton's proportions and rest directions
// differ from the model's, and the hips stand on the frame's root.
import { describe, expect, it, vi } from 'vitest';
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { Group, Quaternion, Vector3 } from 'three';
import type { VRM } from '@pixiv/three-vrm';
import { parseVrm } from '../../src/scene/vrm_loader';
import { VrmRig } from '../../src/scene/vrm_rig';
import { DEFAULT_PROPORTIONS, measureProportions, type Proportions } from '../../src/scene/vrm_proportions';
import { validProportions } from '../../src/proto';
import { J, JOINT_COUNT, JOINT_NAMES, JOINT_PARENTS } from '../../src/body/joints';
import { makeWorldPose, solveWorldPose } from '../../src/body/skeleton';
import type { BodyState, Quat, Vec3 } from '../../src/body/types';
import { REST } from './fixtures';

const file = (rel: string) => {
  const b = readFileSync(fileURLToPath(new URL(rel, import.meta.url)));
  return b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength) as ArrayBuffer;
};
// Parsing a model takes a few hundred ms, far more on a loaded machine.
vi.setConfig({ testTimeout: 30_000 });

const MODELS = {
  'VRM 1.0': '../../public/avatars/mannequin.vrm',
  'VRM 0.x': '../fixtures/mannequin-vrm0.vrm',
};

const axisAngle = (x: number, y: number, z: number, a: number): Quat => {
  const q = new Quaternion().setFromAxisAngle(new Vector3(x, y, z).normalize(), a);
  return [q.x, q.y, q.z, q.w];
};

// A pose with every kind of joint bent: turned about, leaning, one arm raised and bent, one knee
// bent, a foot pitched, the head turned.
function bentBody(): BodyState {
  const r: Quat[] = Array.from({ length: JOINT_COUNT }, () => [0, 0, 0, 1] as Quat);
  r[J.hips] = axisAngle(0, 1, 0, Math.PI - 0.4);
  r[J.spine] = axisAngle(1, 0, 0, 0.25);
  r[J.chest] = axisAngle(0, 0, 1, 0.1);
  r[J.head] = axisAngle(0, 1, 0, 0.6);
  r[J.leftUpperArm] = axisAngle(0, 0, 1, 0.9);
  r[J.leftLowerArm] = axisAngle(0, 1, 0, 1.1);
  r[J.rightUpperArm] = axisAngle(0, 0, 1, 1.2);
  r[J.rightLowerArm] = axisAngle(0, 1, 0, -0.7);
  r[J.leftUpperLeg] = axisAngle(1, 0, 0, -0.6);
  r[J.leftLowerLeg] = axisAngle(1, 0, 0, 0.9);
  r[J.rightFoot] = axisAngle(1, 0, 0, 0.3);
  return { id: 1, lastSeq: 0, root: [1.5, 0.9, -2], rotations: r, feet: [0, 0] };
}

async function load(path: string): Promise<{ vrm: VRM; rig: VrmRig }> {
  const vrm = await parseVrm(file(path));
  const group = new Group();
  group.add(vrm.scene);
  return { vrm, rig: new VrmRig(vrm) };
}

const rawWorld = (vrm: VRM, joint: number) =>
  vrm.humanoid.getRawBoneNode(JOINT_NAMES[joint] as never)!.getWorldPosition(new Vector3());

describe.each(Object.entries(MODELS))('the mannequin as %s', (_, path) => {
  it('has a bone for each of the 22 joints, in a T-pose facing +Z with its left on +X', async () => {
    const { rig } = await load(path);
    for (let i = 0; i < JOINT_COUNT; i++) expect(rig.restPosition(i), JOINT_NAMES[i]).not.toBeNull();
    expect(rig.restPosition(J.leftHand)!.x).toBeGreaterThan(0.6);
    expect(rig.restPosition(J.rightHand)!.x).toBeLessThan(-0.6);
    expect(rig.restPosition(J.leftToes)!.z).toBeGreaterThan(0.1);
    expect(rig.restHipsHeight).toBeCloseTo(0.53 * 1.7, 3);
  });

  it('follows the wire skeleton: segment directions and the hips position match', async () => {
    const { vrm, rig } = await load(path);
    rig.fit(REST);
    const body = bentBody();
    const w = solveWorldPose(REST, body, makeWorldPose());
    rig.pose(w, 1 / 60);
    vrm.scene.updateMatrixWorld(true);
    expect(rawWorld(vrm, J.hips).distanceTo(w.positions[J.hips])).toBeLessThan(1e-5);
    for (let c = 1; c < JOINT_COUNT; c++) {
      const p = JOINT_PARENTS[c];
      if (p === J.hips || JOINT_PARENTS.indexOf(p) !== c) continue; // segments the rig aligns
      const wire = new Vector3().subVectors(w.positions[c], w.positions[p]).normalize();
      const model = new Vector3().subVectors(rawWorld(vrm, c), rawWorld(vrm, p)).normalize();
      expect(model.angleTo(wire), `${JOINT_NAMES[p]} → ${JOINT_NAMES[c]}`).toBeLessThan(1e-3);
    }
  });

  it('stands on the floor in the rest pose of a taller skeleton (scaled by hip height)', async () => {
    const { vrm, rig } = await load(path);
    const tall: Vec3[] = REST.map((o) => [o[0] * 1.1, o[1] * 1.1, o[2] * 1.1]);
    rig.fit(tall);
    expect(rig.scale).toBeCloseTo((0.95 * 1.1) / (0.53 * 1.7), 5);
    const rot: Quat[] = Array.from({ length: JOINT_COUNT }, () => [0, 0, 0, 1] as Quat);
    rot[J.hips] = [0, 1, 0, 0];
    const w = solveWorldPose(tall, { id: 1, lastSeq: 0, root: [0, tall[0][1], 0], rotations: rot, feet: [0, 0] }, makeWorldPose());
    rig.pose(w, 1 / 60);
    vrm.scene.updateMatrixWorld(true);
    // The mannequin's ankle is 3.9 % of its stature above its soles; turned about, its toes face −Z.
    for (const f of [J.leftFoot, J.rightFoot]) expect(rawWorld(vrm, f).y).toBeCloseTo(0.039 * 1.7 * rig.scale, 3);
    expect(rawWorld(vrm, J.leftToes).z).toBeLessThan(rawWorld(vrm, J.leftFoot).z);
    expect(rawWorld(vrm, J.leftHand).x).toBeLessThan(-0.5); // its left is −X once turned
  });
});

describe.each(Object.entries(MODELS))('the proportions of the mannequin as %s', (_, path) => {
  it('are the default humanoid it was built from (tools/make_mannequin.py)', async () => {
    const { rig } = await load(path);
    const p = measureProportions(rig);
    expect(p).not.toBeNull();
    for (const [k, v] of Object.entries(DEFAULT_PROPORTIONS)) {
      expect(p![k as keyof Proportions], k).toBeCloseTo(v, 3);
    }
  });

  it('follow the model: a longer forearm gives a larger fraction; disordered heights are invalid', async () => {
    const { rig } = await load(path);
    const base = measureProportions(rig)!;
    // The same model with its left hand 5 cm further out (a forearm 5 cm longer).
    const longerArm = {
      vrm: rig.vrm,
      restPosition: (j: number) => {
        const p = rig.restPosition(j);
        return p && j === J.leftHand ? p.clone().add(new Vector3(0.05, 0, 0)) : p;
      },
    } as unknown as VrmRig;
    const longer = measureProportions(longerArm)!;
    expect(longer.forearm_length - base.forearm_length).toBeCloseTo(0.05 / 1.7, 3);
    expect(validProportions({ ...base, knee_height: base.hip_height + 0.01 })).toBe(false);
  });
});
