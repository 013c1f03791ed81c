// Forward kinematics of the wire skeleton (docs/protocol.md, docs/conventions.md):
//   rot_ws[0] = rotations[0]            (hips, relative to the world; includes the 180° yaw)
//   pos_ws[0] = root                    (hips position in world space)
//   rot_ws[i] = rot_ws[parent] · rotations[i]
//   pos_ws[i] = pos_ws[parent] + rot_ws[parent] · restOffsets[i]
import { Quaternion, Vector3 } from 'three';
import { JOINT_COUNT, JOINT_PARENTS } from './joints';
import type { BodyState, Vec3 } from './types';

export interface WorldPose {
  positions: Vector3[];
  rotations: Quaternion[];
}

export function makeWorldPose(): WorldPose {
  const positions: Vector3[] = [];
  const rotations: Quaternion[] = [];
  for (let i = 0; i < JOINT_COUNT; i++) {
    positions.push(new Vector3());
    rotations.push(new Quaternion());
  }
  return { positions, rotations };
}

const tmp = new Vector3();
const tmpQ = new Quaternion();

/** Computes every joint's world position and rotation into `out` (allocates nothing). */
export function solveWorldPose(restOffsets: readonly Vec3[], body: BodyState, out: WorldPose): WorldPose {
  for (let i = 0; i < JOINT_COUNT; i++) {
    const r = body.rotations[i];
    tmpQ.set(r[0], r[1], r[2], r[3]);
    const p = JOINT_PARENTS[i];
    if (p < 0) {
      out.rotations[i].copy(tmpQ);
      out.positions[i].set(body.root[0], body.root[1], body.root[2]);
    } else {
      out.rotations[i].multiplyQuaternions(out.rotations[p], tmpQ);
      const o = restOffsets[i];
      tmp.set(o[0], o[1], o[2]).applyQuaternion(out.rotations[p]);
      out.positions[i].addVectors(out.positions[p], tmp);
    }
  }
  return out;
}

/** Rest-pose height of the skeleton: head joint above the floor (for labels and framing). */
export function restHeadHeight(restOffsets: readonly Vec3[]): number {
  let y = 0;
  for (let i = 5; i >= 0; i = JOINT_PARENTS[i]) y += restOffsets[i][1];
  return y;
}
