// The 22-joint humanoid of docs/conventions.md (VRM 1.0 names, wire order), for the renderer.
// The tables themselves are the protocol codec's (src/proto/wire.ts): one copy in the package.

import { FootState, JOINT_COUNT, JOINT_NAMES, JOINT_PARENTS } from '../proto/wire';

export { JOINT_COUNT, JOINT_NAMES, JOINT_PARENTS };

export type JointName = (typeof JOINT_NAMES)[number];

export const J = Object.fromEntries(JOINT_NAMES.map((n, i) => [n, i])) as Record<JointName, number>;

/** Foot states on the wire: 0 planted, 1 stepping, 2 resetting. */
export const FOOT_PLANTED = FootState.Planted;
export const FOOT_STEPPING = FootState.Stepping;
export const FOOT_RESETTING = FootState.Resetting;
