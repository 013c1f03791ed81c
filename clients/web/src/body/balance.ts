// What the debug overlay draws (the paper's Fig. 3): the centre of mass (COM), its projection on
// the ground Q, and the centre of pressure (COP, the midpoint of the two feet on the ground).
// The server's frame may carry COM and COP (the debug flag); when it does not, the viewer estimates
// them from the joint positions with de Leva's (1996) segment masses, the solver's table
// (./segment_masses.ts, generated from proto/spec/segment_masses.json; female trunk from its three
// parts, normalised by the total).
import { Vector3 } from 'three';
import { J } from './joints';
import { SEGMENT_MASS_FRACTION } from './segment_masses';
import type { Sex, Vec3 } from './types';
import type { WorldPose } from './skeleton';

const a = new Vector3();

/** Mass-weighted mean of segment midpoints (world space). */
export function estimateCom(w: WorldPose, sex: Sex): Vec3 {
  const m = SEGMENT_MASS_FRACTION[sex];
  const p = w.positions;
  const acc = new Vector3();
  let total = 0;
  const seg = (i: number, j: number, fraction: number) => {
    a.addVectors(p[i], p[j]).multiplyScalar(0.5);
    acc.addScaledVector(a, fraction);
    total += fraction;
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
