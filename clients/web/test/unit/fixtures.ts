import type { Vec3 } from '../../src/body/types';

// A plausible rest skeleton (m): hips 0.95 m above the floor, legs straight down, arms out (T-pose
// along ±X; left is +X in model space).
export const REST: Vec3[] = [
  [0, 0.95, 0], [0, 0.1, 0], [0, 0.12, 0], [0, 0.12, 0], [0, 0.1, 0], [0, 0.08, 0],
  [0.03, 0.08, 0], [0.12, 0, 0], [0.28, 0, 0], [0.25, 0, 0],
  [-0.03, 0.08, 0], [-0.12, 0, 0], [-0.28, 0, 0], [-0.25, 0, 0],
  [0.09, -0.05, 0], [0, -0.42, 0], [0, -0.4, 0], [0, -0.06, 0.12],
  [-0.09, -0.05, 0], [0, -0.42, 0], [0, -0.4, 0], [0, -0.06, 0.12],
];

