// Retargets the wire's 22 joints (src/body/skeleton.ts world pose) onto a VRM's humanoid through
// three-vrm's normalized human bones.
//
// What is assumed, and what is corrected:
// - Both rest poses are T-poses facing +Z with the avatar's left on +X: the wire's by definition
//   (docs/conventions.md: identity rotations give the rest offsets), a VRM 1.0 model's by its
//   spec, a VRM 0.x model's after VRMUtils.rotateVRM0 turns its scene 180° (it faces −Z in its own
//   file). three-vrm's normalized bones have identity rest rotations in that pose whatever the
//   model's own bone axes are, so a rotation meant for the wire's rest pose can drive them.
// - A real model's T-pose is rarely exactly the wire's: arms a little down, legs a little apart, a
//   foot pitched differently. For every bone with a segment (shoulder → upper arm, upper arm →
//   elbow, …, foot → toes) the rest direction of the model's segment is turned onto the wire's by
//   the shortest rotation Δ (no twist about the segment: both rigs are assumed to agree on it). The
//   bone's world rotation becomes W·Δ, so the model's segment points where the wire's does, and
//   its local rotation is the parent's (W_p·Δ_p)⁻¹ times that.
// - Bones the model lacks (VRM makes chest, upperChest, neck, shoulders and toes optional) are
//   skipped: the next present bone takes its rotation relative to its nearest present ancestor,
//   so what the missing joint did is folded into it.
// - Sizes differ: the model is scaled uniformly so its hips stand as high as the wire skeleton's
//   rest hips (straight legs then reach the floor); the hips go where the frame's root says.
import { Object3D, Quaternion, Vector3 } from 'three';
import type { VRM } from '@pixiv/three-vrm';
import { J, JOINT_COUNT, JOINT_NAMES, JOINT_PARENTS } from '../body/joints';
import type { WorldPose } from '../body/skeleton';
import type { Vec3 } from '../body/types';

/** The child whose rest offset is each joint's segment (−1: none, or several limbs branch off). */
const SEGMENT_CHILD: readonly number[] = JOINT_NAMES.map((_, i) => {
  if (i === J.hips) return -1; // the spine and both legs
  // The first child: for upperChest the neck (the shoulders branch off the trunk); leaves have none.
  return JOINT_PARENTS.indexOf(i);
});

const tmpQ = new Quaternion();
const tmpV = new Vector3();
const tmpA = new Vector3();

export class VrmRig {
  readonly vrm: VRM;
  /** The normalized bone of each wire joint, or null when the model has none. */
  private readonly nodes: (Object3D | null)[];
  /** Nearest ancestor joint with a bone, per joint (−1 for the hips). */
  private readonly anchor: number[];
  /** Rest positions of the normalized bones, model space facing +Z, unscaled (m). */
  private readonly restPos: Vector3[];
  /** The scene's own turn (VRM 0.x: 180° about +Y), applied to the rig by conjugation. */
  private readonly sceneTurn: Quaternion;
  private readonly sceneTurnInv: Quaternion;
  private readonly delta: Quaternion[] = [];
  private readonly boneWorld: Quaternion[] = [];
  private offsets: readonly Vec3[] | null = null;
  scale = 1;

  constructor(vrm: VRM) {
    this.vrm = vrm;
    const h = vrm.humanoid;
    h.resetNormalizedPose();
    this.nodes = JOINT_NAMES.map((n) => h.getNormalizedBoneNode(n as never) ?? null);
    if (!this.nodes[J.hips]) throw new Error('VRM has no hips bone');
    this.anchor = JOINT_PARENTS.map((_, i) => {
      let a = JOINT_PARENTS[i];
      while (a >= 0 && !this.nodes[a]) a = JOINT_PARENTS[a];
      return a;
    });
    this.sceneTurn = vrm.scene.quaternion.clone();
    this.sceneTurnInv = this.sceneTurn.clone().invert();
    // Rest positions in the scene's frame (scale 1), then turned to face +Z.
    const parent = vrm.scene.parent;
    parent?.remove(vrm.scene);
    const savedScale = vrm.scene.scale.clone();
    const savedPos = vrm.scene.position.clone();
    vrm.scene.scale.setScalar(1);
    vrm.scene.position.set(0, 0, 0);
    vrm.scene.updateMatrixWorld(true);
    this.restPos = this.nodes.map((n) => (n ? n.getWorldPosition(new Vector3()) : new Vector3()));
    vrm.scene.scale.copy(savedScale);
    vrm.scene.position.copy(savedPos);
    parent?.add(vrm.scene);
    for (let i = 0; i < JOINT_COUNT; i++) {
      this.delta.push(new Quaternion());
      this.boneWorld.push(new Quaternion());
    }
  }

  /** Rest height of the model's hips above its origin (m, unscaled). */
  get restHipsHeight(): number {
    return this.restPos[J.hips].y;
  }

  /** Rest position of a joint's bone, model space facing +Z, unscaled (m); null if absent. */
  restPosition(joint: number): Vector3 | null {
    return this.nodes[joint] ? this.restPos[joint] : null;
  }

  /** Fits the model to a wire skeleton: the per-bone rest corrections Δ and the scale. */
  fit(restOffsets: readonly Vec3[]): void {
    this.offsets = restOffsets;
    for (let i = 0; i < JOINT_COUNT; i++) {
      const c = SEGMENT_CHILD[i];
      this.delta[i].identity();
      if (c < 0 || !this.nodes[i] || !this.nodes[c]) continue;
      tmpA.subVectors(this.restPos[c], this.restPos[i]);
      const o = restOffsets[c];
      tmpV.set(o[0], o[1], o[2]);
      if (tmpA.lengthSq() < 1e-10 || tmpV.lengthSq() < 1e-10) continue;
      this.delta[i].setFromUnitVectors(tmpA.normalize(), tmpV.normalize());
    }
    const wireHips = restOffsets[J.hips][1];
    this.scale = this.restHipsHeight > 1e-3 && wireHips > 1e-3 ? wireHips / this.restHipsHeight : 1;
    this.vrm.scene.scale.setScalar(this.scale);
  }

  /** Collapses the head (the own avatar under a headset, whose head would fill the view). */
  hideHead(hidden: boolean): void {
    this.vrm.humanoid.getRawBoneNode('head')?.scale.setScalar(hidden ? 1e-3 : 1);
  }

  /** Poses the normalized bones from a wire world pose (after fit()), then updates the VRM. */
  pose(w: WorldPose, dtS: number): void {
    if (!this.offsets) throw new Error('VrmRig.pose before fit');
    for (let i = 0; i < JOINT_COUNT; i++) {
      const node = this.nodes[i];
      if (!node) continue;
      const world = this.boneWorld[i].multiplyQuaternions(w.rotations[i], this.delta[i]);
      const a = this.anchor[i];
      if (a < 0) node.quaternion.copy(world);
      else node.quaternion.copy(tmpQ.copy(this.boneWorld[a]).invert().multiply(world));
      // In the scene's frame: conjugate by its turn (identity for VRM 1.0).
      node.quaternion.premultiply(this.sceneTurnInv).multiply(this.sceneTurn);
    }
    const hips = this.nodes[J.hips]!;
    hips.position.copy(w.positions[J.hips]).applyQuaternion(this.sceneTurnInv).divideScalar(this.scale);
    this.vrm.update(dtS);
  }
}
