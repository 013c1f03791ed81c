import { describe, expect, it } from 'vitest';
import { Object3D, Quaternion, Vector3 } from 'three';
import { makeWorldPose, restHeadHeight, solveWorldPose } from '../../src/body/skeleton';
import { J, JOINT_COUNT, JOINT_PARENTS } from '../../src/body/joints';
import type { BodyState, Quat, Vec3 } from '../../src/body/types';
import { REST } from './fixtures';

const ID: Quat = [0, 0, 0, 1];
function body(rotations: Quat[] = Array(JOINT_COUNT).fill(ID), root: Vec3 = [0, 0.95, 0]): BodyState {
  return { id: 1, lastSeq: 0, root, rotations, feet: [0, 0] };
}
const yaw = (a: number): Quat => [0, Math.sin(a / 2), 0, Math.cos(a / 2)];
const near = (v: Vector3, e: Vec3) => {
  expect(v.x).toBeCloseTo(e[0], 6);
  expect(v.y).toBeCloseTo(e[1], 6);
  expect(v.z).toBeCloseTo(e[2], 6);
};

describe('solveWorldPose', () => {
  it('places the rest pose by summing offsets, hips at the root, feet on the floor', () => {
    const w = solveWorldPose(REST, body(), makeWorldPose());
    near(w.positions[J.hips], [0, 0.95, 0]);
    near(w.positions[J.head], [0, 0.95 + 0.1 + 0.12 + 0.12 + 0.1 + 0.08, 0]);
    near(w.positions[J.leftHand], [0.03 + 0.12 + 0.28 + 0.25, 0.95 + 0.34 + 0.08, 0]);
    near(w.positions[J.leftFoot], [0.09, 0.08, 0]);
    near(w.positions[J.rightToes], [-0.09, 0.02, 0.12]);
  });

  it('ignores the hips rest offset: the root is the hips position in world space', () => {
    const w = solveWorldPose(REST, body(undefined, [2, 1, -3]), makeWorldPose());
    near(w.positions[J.hips], [2, 1, -3]);
    near(w.positions[J.spine], [2, 1.1, -3]);
  });

  it('applies the 180° yaw of the hips to the whole body: the avatar then faces −Z and its left is −X', () => {
    const rots = Array(JOINT_COUNT).fill(ID);
    rots[0] = yaw(Math.PI);
    const w = solveWorldPose(REST, body(rots), makeWorldPose());
    near(w.positions[J.leftHand], [-(0.03 + 0.12 + 0.28 + 0.25), 1.37, 0]);
    near(w.positions[J.leftToes], [-0.09, 0.02, -0.12]);
  });

  it('composes local rotations down the chain (a 90° knee bends the shin backwards)', () => {
    const rots: Quat[] = Array(JOINT_COUNT).fill(ID);
    const s = Math.SQRT1_2;
    rots[J.leftLowerLeg] = [s, 0, 0, s]; // +90° about +X: −Y turns to −Z (backwards: the avatar faces +Z)
    const w = solveWorldPose(REST, body(rots), makeWorldPose());
    near(w.positions[J.leftLowerLeg], [0.09, 0.48, 0]);
    near(w.positions[J.leftFoot], [0.09, 0.48, -0.4]);
    // the foot inherits the knee rotation: the toes offset (0, −0.06, 0.12) is turned too
    near(w.positions[J.leftToes], [0.09, 0.48 - 0.12, -0.4 - 0.06]);
    const q = w.rotations[J.leftToes];
    expect(q.angleTo(new Quaternion(s, 0, 0, s))).toBeLessThan(1e-6);
  });

  it('matches a three.js Object3D hierarchy for random rotations', () => {
    const rots: Quat[] = [];
    let seed = 7;
    const rnd = () => ((seed = (seed * 16807) % 2147483647) / 2147483647) * 2 - 1;
    for (let i = 0; i < JOINT_COUNT; i++) {
      const q = new Quaternion(rnd(), rnd(), rnd(), rnd()).normalize();
      rots.push([q.x, q.y, q.z, q.w]);
    }
    const root: Vec3 = [0.3, 0.9, -1.2];
    const w = solveWorldPose(REST, body(rots, root), makeWorldPose());
    const nodes: Object3D[] = [];
    for (let i = 0; i < JOINT_COUNT; i++) {
      const o = new Object3D();
      o.quaternion.set(...rots[i]);
      if (JOINT_PARENTS[i] < 0) o.position.set(...root);
      else {
        o.position.set(...REST[i]);
        nodes[JOINT_PARENTS[i]].add(o);
      }
      nodes.push(o);
    }
    nodes[0].updateMatrixWorld(true);
    for (let i = 0; i < JOINT_COUNT; i++) {
      const p = new Vector3().setFromMatrixPosition(nodes[i].matrixWorld);
      expect(p.distanceTo(w.positions[i])).toBeLessThan(1e-6);
      const q = new Quaternion();
      nodes[i].getWorldQuaternion(q);
      expect(q.angleTo(w.rotations[i])).toBeLessThan(1e-5);
    }
  });

  it('gives the rest head height', () => {
    expect(restHeadHeight(REST)).toBeCloseTo(0.95 + 0.52, 6);
  });
});
