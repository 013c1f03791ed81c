// The 22-joint humanoid of docs/conventions.md (VRM 1.0 names, wire order). Kept here as plain data
// so the renderer and the tests need nothing else; the proto codec carries the same tables.

export const JOINT_COUNT = 22;

export const JOINT_NAMES = [
  'hips', 'spine', 'chest', 'upperChest', 'neck', 'head',
  'leftShoulder', 'leftUpperArm', 'leftLowerArm', 'leftHand',
  'rightShoulder', 'rightUpperArm', 'rightLowerArm', 'rightHand',
  'leftUpperLeg', 'leftLowerLeg', 'leftFoot', 'leftToes',
  'rightUpperLeg', 'rightLowerLeg', 'rightFoot', 'rightToes',
] as const;

export type JointName = (typeof JOINT_NAMES)[number];

export const JOINT_PARENTS: readonly number[] = [
  -1, 0, 1, 2, 3, 4, 3, 6, 7, 8, 3, 10, 11, 12, 0, 14, 15, 16, 0, 18, 19, 20,
];

export const J = Object.fromEntries(JOINT_NAMES.map((n, i) => [n, i])) as Record<JointName, number>;

/** Foot states on the wire: 0 planted, 1 stepping, 2 resetting. */
export const FOOT_PLANTED = 0;
export const FOOT_STEPPING = 1;
export const FOOT_RESETTING = 2;
