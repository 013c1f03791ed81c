// The proportions of a VRM model, as the calibrate message carries them (docs/protocol.md §3,
// "The avatar's proportions"): each landmark of the server's humanoid measured on the model's
// normalized rest pose (a T-pose facing +Z), as a fraction of the model's stature.
//
// Landmarks: the heights are the bones' (head joint = the head bone, shoulders = the upper arms,
// hips = the upper legs, knees = the lower legs, ankles = the feet), the eyes are the head bone
// plus the model's look-at offset, the stature is the top of its meshes. What a model cannot say
// (no look-at offset, no toes or middle finger, no chest) keeps the server's default fraction.
import { Box3, Mesh, type Object3D } from 'three';
import type { VRM } from '@pixiv/three-vrm';
import { J } from '../body/joints';
import type { VrmRig } from './vrm_rig';
import { validProportions, type Proportions } from '../proto';

export type { Proportions };

/** The server's default humanoid (core's HumanoidProportions, male). */
export const DEFAULT_PROPORTIONS: Readonly<Proportions> = {
  eye_height: 0.936, chin_height: 0.870, neck_height: 0.818, shoulder_height: 0.818,
  hip_height: 0.530, knee_height: 0.285, ankle_height: 0.039, shoulder_width: 0.259,
  hip_width: 0.191, upper_arm_length: 0.186, forearm_length: 0.146, hand_length: 0.108,
  foot_length: 0.152, eye_forward: 0.055, upper_trunk_share: 0.401, middle_trunk_share: 0.357,
};

/** Height of the top of the model's meshes above its origin, in its rest pose (m, unscaled). */
function restStature(vrm: VRM): number {
  const box = new Box3();
  const saved = vrm.scene.scale.clone();
  vrm.scene.scale.setScalar(1);
  vrm.scene.updateMatrixWorld(true);
  vrm.scene.traverse((o: Object3D) => {
    if (o instanceof Mesh) {
      o.geometry.computeBoundingBox();
      if (o.geometry.boundingBox) box.union(o.geometry.boundingBox.clone().applyMatrix4(o.matrixWorld));
    }
  });
  vrm.scene.scale.copy(saved);
  vrm.scene.updateMatrixWorld(true);
  return box.isEmpty() ? 0 : box.max.y - Math.min(0, box.min.y);
}

/**
 * The model's proportions, or null when it lacks a bone the measurement needs (arms, legs, head)
 * or the result would not be valid on the wire. `rig` must hold the model at rest (before pose()).
 */
export function measureProportions(rig: VrmRig): Proportions | null {
  const at = (j: number) => rig.restPosition(j);
  const need = [J.hips, J.head, J.leftUpperArm, J.rightUpperArm, J.leftLowerArm, J.leftHand,
    J.leftUpperLeg, J.rightUpperLeg, J.leftLowerLeg, J.leftFoot].map(at);
  if (need.some((p) => p === null)) return null;
  const [, head, lUpperArm, rUpperArm, lLowerArm, lHand, lUpperLeg, rUpperLeg, lLowerLeg, lFoot] = need as NonNullable<(typeof need)[number]>[];
  const h = restStature(rig.vrm);
  if (!(h > 0.3)) return null;
  const p: Proportions = { ...DEFAULT_PROPORTIONS };
  const eyes = rig.vrm.lookAt?.offsetFromHeadBone;
  if (eyes && eyes.y > 0) {
    p.eye_height = (head.y + eyes.y) / h;
    // Eyes are in front of the head joint; the offset's sign of z differs between VRM versions
    // (three-vrm flips a 0.x model's), so only its size is taken.
    p.eye_forward = Math.abs(eyes.z) / h;
  } else {
    p.eye_height = (head.y + 0.5 * (h - head.y)) / h;
  }
  p.chin_height = head.y / h;
  p.shoulder_height = (lUpperArm.y + rUpperArm.y) / 2 / h;
  const neck = at(J.neck);
  p.neck_height = Math.max(p.shoulder_height, neck ? neck.y / h : p.shoulder_height);
  const hipY = (lUpperLeg.y + rUpperLeg.y) / 2;
  p.hip_height = hipY / h;
  p.knee_height = lLowerLeg.y / h;
  p.ankle_height = lFoot.y / h;
  p.shoulder_width = Math.abs(lUpperArm.x - rUpperArm.x) / h;
  // The server puts the hip joints a quarter of the hip width either side of the middle.
  p.hip_width = 2 * Math.abs(lUpperLeg.x - rUpperLeg.x) / h;
  p.upper_arm_length = lUpperArm.distanceTo(lLowerArm) / h;
  p.forearm_length = lLowerArm.distanceTo(lHand) / h;
  const toes = at(J.leftToes);
  // The server's toes joint is 0.55 of the foot length in front of the ankle.
  if (toes && toes.z > lFoot.z) p.foot_length = (toes.z - lFoot.z) / 0.55 / h;
  const spine = at(J.spine), chest = at(J.chest);
  const neckY = p.neck_height * h;
  if (spine && chest && neckY > hipY) {
    p.upper_trunk_share = Math.max(0, (neckY - chest.y) / (neckY - hipY));
    p.middle_trunk_share = Math.max(0, (chest.y - spine.y) / (neckY - hipY));
  }
  return validProportions(p) ? p : null;
}
