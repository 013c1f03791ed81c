// What the debug overlay draws (the paper's Fig. 3): the centre of mass (COM), its projection on
// the ground Q, and the centre of pressure (COP, the midpoint of the two feet on the ground).
// The server's frame may carry COM and COP (the debug flag); when it does not, the viewer estimates
// them from the joint positions with de Leva's (1996) segment masses, the same table the solver
// uses (female trunk from its three parts, normalised by the total).
import { Vector3 } from 'three';
import { J } from './joints';
import type { Sex, Vec3 } from './types';
import type { WorldPose } from './skeleton';

// Percent of body mass per segment.
const MASS = {
  male: { head: 6.94, upperTrunk: 15.96, middleTrunk: 16.33, lowerTrunk: 11.17, upperArm: 2.71, forearm: 1.62, hand: 0.61, thigh: 14.16, shank: 4.33, foot: 1.37 },
  female: { head: 6.68, upperTrunk: 15.45, middleTrunk: 14.65, lowerTrunk: 12.47, upperArm: 2.55, forearm: 1.38, hand: 0.56, thigh: 14.78, shank: 4.81, foot: 1.29 },
} as const;

const a = new Vector3();

/** Mass-weighted mean of segment midpoints (world space). */
export function estimateCom(w: WorldPose, sex: Sex): Vec3 {
  const m = MASS[sex];
  const p = w.positions;
  const acc = new Vector3();
  let total = 0;
  const seg = (i: number, j: number, pct: number) => {
    a.addVectors(p[i], p[j]).multiplyScalar(0.5);
    acc.addScaledVector(a, pct);
    total += pct;
  };
  seg(J.head, J.head, m.head);
  seg(J.upperChest, J.neck, m.upperTrunk);
  seg(J.spine, J.upperChest, m.middleTrunk);
  seg(J.hips, J.spine, m.lowerTrunk);
  for (const s of ['left', 'right'] as const) {
    seg(J[`${s}UpperArm`], J[`${s}LowerArm`], m.upperArm);
    seg(J[`${s}LowerArm`], J[`${s}Hand`], m.forearm);
    seg(J[`${s}Hand`], J[`${s}Hand`], m.hand);
    seg(J[`${s}UpperLeg`], J[`${s}LowerLeg`], m.thigh);
    seg(J[`${s}LowerLeg`], J[`${s}Foot`], m.shank);
    seg(J[`${s}Foot`], J[`${s}Toes`], m.foot);
  }
  acc.divideScalar(total);
  return [acc.x, acc.y, acc.z];
}

/** The paper's COP: midpoint of the two feet, on the ground (y = 0). */
export function estimateCop(w: WorldPose): Vec3 {
  const l = w.positions[J.leftFoot], r = w.positions[J.rightFoot];
  return [(l.x + r.x) / 2, 0, (l.z + r.z) / 2];
}

/** θ = angle between COP→COM and up, radians (Algorithm 1's balance test uses θ > 10°). */
export function imbalanceAngle(com: Vec3, cop: Vec3): number {
  const dx = com[0] - cop[0], dy = com[1] - cop[1], dz = com[2] - cop[2];
  const len = Math.hypot(dx, dy, dz);
  return len > 0 ? Math.acos(Math.min(1, Math.max(-1, dy / len))) : 0;
}
