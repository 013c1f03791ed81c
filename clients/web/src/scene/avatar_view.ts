// One avatar, posed each frame in world space from solveWorldPose() (src/body/skeleton.ts): drawn
// as a skinned VRM model once one is set (setSkin; src/scene/vrm_rig.ts retargets the joints), and
// as capsules per bone, built from the welcome skeleton's rest offsets, until then or when the
// capsule view is chosen (setCapsules, for debugging). For the user's own avatar the head and hands
// can be overridden by local tracking.
import {
  BufferGeometry, CanvasTexture, CapsuleGeometry, Color, Group, Line, LineBasicMaterial, Mesh,
  MeshStandardMaterial, Quaternion, RingGeometry, SphereGeometry, Sprite, SpriteMaterial, Vector3,
  CircleGeometry, MeshBasicMaterial, BoxGeometry, DoubleSide, Box3, SkinnedMesh,
} from 'three';
import { J, JOINT_COUNT, JOINT_NAMES, JOINT_PARENTS, FOOT_PLANTED, FOOT_STEPPING } from '../body/joints';
import { makeWorldPose, solveWorldPose, type WorldPose } from '../body/skeleton';
import { estimateCom, estimateCop } from '../body/balance';
import type { VRM } from '@pixiv/three-vrm';
import { VrmRig } from './vrm_rig';
import { disposeVrm } from './vrm_loader';
import { measureProportions, type Proportions } from './vrm_proportions';
import type { AvatarMeta, BodyState, DevicePose, Vec3 } from '../body/types';

const UP = new Vector3(0, 1, 0);

/** Radius of the capsule from joint `parent` to its child, by the parent's name. */
function boneRadius(parent: string, child: string): number {
  if (parent === 'hips') return child === 'spine' ? 0.115 : 0.085;
  const table: Record<string, number> = {
    spine: 0.12, chest: 0.13, upperChest: child === 'neck' ? 0.055 : 0.06, neck: 0.05,
    leftShoulder: 0.05, rightShoulder: 0.05, leftUpperArm: 0.046, rightUpperArm: 0.046,
    leftLowerArm: 0.038, rightLowerArm: 0.038, leftUpperLeg: 0.072, rightUpperLeg: 0.072,
    leftLowerLeg: 0.052, rightLowerLeg: 0.052, leftFoot: 0.042, rightFoot: 0.042,
  };
  return table[parent] ?? 0.04;
}

export const FOOT_COLORS = { planted: 0x2ecc71, stepping: 0xff8c1a, resetting: 0xe74c3c } as const;
export function footColor(state: number): number {
  return state === FOOT_PLANTED ? FOOT_COLORS.planted : state === FOOT_STEPPING ? FOOT_COLORS.stepping : FOOT_COLORS.resetting;
}

interface Bone {
  mesh: Mesh;
  parent: number;
  child: number;
  restLength: number;
}

export interface Overrides {
  head?: DevicePose | null;
  left?: DevicePose | null;
  right?: DevicePose | null;
  hideHead?: boolean;
}

const v = new Vector3();
const q = new Quaternion();
const yaw180 = new Quaternion(0, 1, 0, 0);
// From the HMD (eyes) to the head joint, in the head's frame (faces +Z): down and back. The
// server says where the eyes are on each avatar (AvatarMeta.eyes, protocol.md §3); this is only
// the fallback for a server that does not.
const EYE_TO_HEAD_FALLBACK = new Vector3(0, -0.09, -0.07);

export class AvatarView {
  readonly group = new Group();
  readonly world: WorldPose = makeWorldPose();
  meta: AvatarMeta;
  /** The capsule figure (bones, head, visor, hands). */
  readonly capsules = new Group();
  private skin: VrmRig | null = null;
  private capsulesChosen = false;
  private lastUpdateS = -1;
  private bones: Bone[] = [];
  private head: Mesh;
  private visor: Mesh;
  private hands: Mesh[];
  private footMeshes: Mesh[] = [];
  private label: Sprite | null = null;
  private readonly material: MeshStandardMaterial;
  private readonly jointMaterial: MeshStandardMaterial;
  private readonly footMaterials: MeshStandardMaterial[];
  // Debug overlay
  readonly debug = new Group();
  private comMesh: Mesh;
  private qMesh: Mesh;
  private copMesh: Mesh;
  private comLine: Line;
  private footRings: Mesh[];
  lastBody: BodyState | null = null;
  com: Vec3 = [0, 0, 0];
  cop: Vec3 = [0, 0, 0];

  constructor(meta: AvatarMeta, color: Color, isSelf: boolean) {
    this.meta = meta;
    this.group.name = `avatar-${meta.id}`;
    this.material = new MeshStandardMaterial({ color, roughness: 0.55, metalness: 0.05 });
    this.jointMaterial = new MeshStandardMaterial({ color: color.clone().multiplyScalar(0.7), roughness: 0.6 });
    this.footMaterials = [0, 1].map(() => new MeshStandardMaterial({ color: color.clone().multiplyScalar(0.8), roughness: 0.6 }));
    this.head = new Mesh(new SphereGeometry(0.105, 24, 16), this.material);
    this.head.name = 'head';
    this.visor = new Mesh(new BoxGeometry(0.13, 0.045, 0.05), new MeshStandardMaterial({ color: isSelf ? 0xffd24a : 0x20252b, roughness: 0.3 }));
    this.hands = [0, 1].map(() => new Mesh(new SphereGeometry(0.05, 16, 12), this.jointMaterial));
    for (const m of [this.head, this.visor, ...this.hands]) {
      m.castShadow = true;
      this.capsules.add(m);
    }
    this.capsules.name = 'capsules';
    this.group.add(this.capsules);
    this.buildBones();

    // Debug overlay (drawn on top, no depth test so it shows through the body)
    const overlay = (c: number) => new MeshBasicMaterial({ color: c, depthTest: false, transparent: true, opacity: 0.95, side: DoubleSide });
    this.comMesh = new Mesh(new SphereGeometry(0.045, 16, 12), overlay(0xffe600));
    this.qMesh = new Mesh(new RingGeometry(0.035, 0.06, 24), overlay(0xffe600));
    this.qMesh.rotation.x = -Math.PI / 2;
    this.copMesh = new Mesh(new CircleGeometry(0.05, 24), overlay(0x00c8ff));
    this.copMesh.rotation.x = -Math.PI / 2;
    const lineGeo = new BufferGeometry().setFromPoints([new Vector3(), new Vector3(), new Vector3()]);
    this.comLine = new Line(lineGeo, new LineBasicMaterial({ color: 0xffe600, depthTest: false, transparent: true }));
    this.footRings = [0, 1].map(() => {
      const r = new Mesh(new RingGeometry(0.09, 0.13, 32), overlay(FOOT_COLORS.planted));
      r.rotation.x = -Math.PI / 2;
      return r;
    });
    for (const m of [this.comMesh, this.qMesh, this.copMesh, this.comLine, ...this.footRings]) {
      m.renderOrder = 10;
      this.debug.add(m);
    }
    this.debug.visible = false;
    this.group.add(this.debug);
  }

  private buildBones(): void {
    for (const b of this.bones) {
      this.capsules.remove(b.mesh);
      b.mesh.geometry.dispose();
    }
    this.bones = [];
    this.footMeshes = [];
    const offsets = this.meta.restOffsets;
    for (let i = 1; i < JOINT_COUNT; i++) {
      const p = JOINT_PARENTS[i];
      const len = Math.hypot(...offsets[i]);
      if (len < 1e-3) continue;
      const pname = JOINT_NAMES[p];
      const r = boneRadius(pname, JOINT_NAMES[i]);
      const geo = new CapsuleGeometry(r, Math.max(len - r, 0.001), 6, 14);
      const isFoot = p === J.leftFoot || p === J.rightFoot || p === J.leftLowerLeg || p === J.rightLowerLeg;
      const side = pname.startsWith('left') ? 0 : 1;
      const mat = p === J.leftFoot || p === J.rightFoot ? this.footMaterials[side] : this.material;
      const mesh = new Mesh(geo, mat);
      mesh.castShadow = true;
      this.capsules.add(mesh);
      this.bones.push({ mesh, parent: p, child: i, restLength: len });
      if (isFoot && (p === J.leftFoot || p === J.rightFoot)) this.footMeshes.push(mesh);
    }
  }

  setMeta(meta: AvatarMeta): void {
    const skeletonChanged = meta.restOffsets.some((o, i) => o.some((c, k) => c !== this.meta.restOffsets[i][k]));
    this.meta = meta;
    if (skeletonChanged) {
      this.buildBones();
      this.skin?.fit(meta.restOffsets);
    }
    if (this.label) this.setLabel(true);
  }

  /** Draws the body as this VRM model (owned by the view from now on), or as capsules (null). */
  setSkin(vrm: VRM | null): void {
    if (this.skin) {
      this.group.remove(this.skin.vrm.scene);
      disposeVrm(this.skin.vrm);
      this.skin = null;
    }
    if (vrm) {
      this.group.add(vrm.scene);
      this.skin = new VrmRig(vrm);
      this.skin.fit(this.meta.restOffsets);
      if (this.lastBody) this.update(this.lastBody);
    }
    this.showChosenFigure();
  }

  /** The proportions of this body's VRM model (null: none set, or not measurable). */
  modelProportions(): Proportions | null {
    return this.skin ? measureProportions(this.skin) : null;
  }

  /** The VRM model of this body, when one is set. */
  get vrm(): VRM | null {
    return this.skin?.vrm ?? null;
  }

  /** Whether the skinned model is drawn (a model is set and capsules are not chosen). */
  get skinned(): boolean {
    return this.skin !== null && !this.capsulesChosen;
  }

  /** World-space bounds of the skinned model as posed now (for tests; walks every vertex). */
  skinBounds(): Box3 | null {
    if (!this.skin) return null;
    const out = new Box3();
    this.skin.vrm.scene.updateMatrixWorld(true);
    this.skin.vrm.scene.traverse((o) => {
      if (!(o instanceof SkinnedMesh)) return;
      o.computeBoundingBox();
      if (o.boundingBox) out.union(o.boundingBox.clone().applyMatrix4(o.matrixWorld));
    });
    return out.isEmpty() ? null : out;
  }

  /** World position of the skinned model's head bone as posed now (for tests); null without a model. */
  skinHead(): Vector3 | null {
    const head = this.skin?.vrm.humanoid.getRawBoneNode('head');
    if (!head) return null;
    this.skin!.vrm.scene.updateMatrixWorld(true);
    return head.getWorldPosition(new Vector3());
  }

  /** Chooses the capsule figure even when a VRM model is set (a view option, for debugging). */
  setCapsules(on: boolean): void {
    this.capsulesChosen = on;
    this.showChosenFigure();
  }

  private showChosenFigure(): void {
    this.capsules.visible = !this.skinned;
    if (this.skin) this.skin.vrm.scene.visible = this.skinned;
  }

  setLabel(visible: boolean): void {
    if (this.label) {
      this.group.remove(this.label);
      (this.label.material as SpriteMaterial).map?.dispose();
      this.label.material.dispose();
      this.label = null;
    }
    if (!visible) return;
    const canvas = document.createElement('canvas');
    canvas.width = 256;
    canvas.height = 64;
    const ctx = canvas.getContext('2d');
    if (ctx) {
      const text = this.meta.name.slice(0, 18);
      ctx.font = '600 40px system-ui, sans-serif';
      const w = Math.min(248, ctx.measureText(text).width + 28);
      ctx.fillStyle = 'rgba(20,24,30,0.75)';
      ctx.beginPath();
      ctx.roundRect(128 - w / 2, 6, w, 52, 16);
      ctx.fill();
      ctx.fillStyle = '#fff';
      ctx.textAlign = 'center';
      ctx.textBaseline = 'middle';
      ctx.fillText(text, 128, 33);
    }
    const tex = new CanvasTexture(canvas);
    this.label = new Sprite(new SpriteMaterial({ map: tex, depthTest: false, transparent: true }));
    this.label.scale.set(0.56, 0.14, 1);
    this.label.renderOrder = 11;
    this.group.add(this.label);
  }

  /** Poses the figure. `o` overrides head and hands from local tracking (own avatar). */
  update(body: BodyState, o: Overrides = {}): void {
    this.lastBody = body;
    const w = solveWorldPose(this.meta.restOffsets, body, this.world);
    if (o.head) {
      q.set(...o.head.orientation).multiply(yaw180);
      w.rotations[J.head].copy(q);
      const eyes = this.meta.eyes;
      if (eyes) v.set(-eyes[0], -eyes[1], -eyes[2]);
      else v.copy(EYE_TO_HEAD_FALLBACK);
      v.applyQuaternion(q);
      w.positions[J.head].set(...o.head.position).add(v);
    }
    if (o.left) w.positions[J.leftHand].set(...o.left.position);
    if (o.right) w.positions[J.rightHand].set(...o.right.position);

    for (const b of this.bones) {
      const a = w.positions[b.parent], c = w.positions[b.child];
      v.subVectors(c, a);
      const len = v.length();
      b.mesh.position.addVectors(a, c).multiplyScalar(0.5);
      if (len > 1e-6) b.mesh.quaternion.setFromUnitVectors(UP, v.divideScalar(len));
      b.mesh.scale.set(1, len / b.restLength, 1);
    }
    // Head: a sphere above the head joint, a visor on its face (+Z of the head is the avatar's front).
    const hq = w.rotations[J.head];
    this.head.position.copy(w.positions[J.head]).add(v.set(0, 0.085, 0.015).applyQuaternion(hq));
    this.visor.position.copy(w.positions[J.head]).add(v.set(0, 0.095, 0.095).applyQuaternion(hq));
    this.visor.quaternion.copy(hq);
    this.head.visible = this.visor.visible = !o.hideHead;
    if (this.skin && this.skinned) {
      const now = performance.now() / 1000;
      const dt = this.lastUpdateS < 0 ? 1 / 60 : Math.min(0.1, Math.max(0, now - this.lastUpdateS));
      this.lastUpdateS = now;
      this.skin.hideHead(!!o.hideHead);
      this.skin.pose(w, dt);
    }
    // Hands: a ball a little past the wrist, along the forearm.
    [J.leftHand, J.rightHand].forEach((h, k) => {
      const elbow = w.positions[JOINT_PARENTS[h]];
      v.subVectors(w.positions[h], elbow).normalize().multiplyScalar(0.05);
      this.hands[k].position.copy(w.positions[h]).add(v);
    });
    if (this.label) this.label.position.copy(w.positions[J.head]).add(v.set(0, 0.33, 0));

    // Foot state tint (always) and the debug overlay (when visible).
    body.feet.forEach((s, k) => this.footMaterials[k].emissive.setHex(s === FOOT_PLANTED ? 0x000000 : footColor(s)).multiplyScalar(0.6));
    this.com = body.com ?? estimateCom(w, this.meta.profile.sex);
    this.cop = body.cop ?? estimateCop(w);
    if (this.debug.visible) this.updateDebug(body, w);
  }

  private updateDebug(body: BodyState, w: WorldPose): void {
    const [cx, cy, cz] = this.com;
    this.comMesh.position.set(cx, cy, cz);
    this.qMesh.position.set(cx, 0.004, cz);
    this.copMesh.position.set(this.cop[0], 0.003, this.cop[2]);
    const pos = this.comLine.geometry.getAttribute('position');
    pos.setXYZ(0, this.cop[0], 0.003, this.cop[2]);
    pos.setXYZ(1, cx, cy, cz);
    pos.setXYZ(2, cx, 0.004, cz);
    pos.needsUpdate = true;
    this.comLine.geometry.computeBoundingSphere();
    [J.leftFoot, J.rightFoot].forEach((f, k) => {
      const p = w.positions[f], t = w.positions[f + 1];
      this.footRings[k].position.set((p.x + t.x) / 2, Math.max(0.002, Math.min(p.y, t.y) - 0.06), (p.z + t.z) / 2);
      (this.footRings[k].material as MeshBasicMaterial).color.setHex(footColor(body.feet[k]));
    });
  }

  setDebug(visible: boolean): void {
    this.debug.visible = visible;
    if (visible && this.lastBody) this.updateDebug(this.lastBody, this.world);
  }

  dispose(): void {
    this.setSkin(null);
    this.group.traverse((o) => {
      if (o instanceof Mesh || o instanceof Line) o.geometry.dispose();
    });
    this.setLabel(false);
    this.material.dispose();
    this.jointMaterial.dispose();
    this.footMaterials.forEach((m) => m.dispose());
  }
}
