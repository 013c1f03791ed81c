import { describe, expect, it } from 'vitest';
import { estimateCom, estimateCop, imbalanceAngle } from '../../src/body/balance';
import { makeWorldPose, solveWorldPose } from '../../src/body/skeleton';
import { J } from '../../src/body/joints';
import type { BodyState, Quat } from '../../src/body/types';
import { REST } from './fixtures';

const ID: Quat = [0, 0, 0, 1];
const standing: BodyState = { id: 1, lastSeq: 0, root: [0.5, 0.95, -1], rotations: Array(22).fill(ID), feet: [0, 0] };

describe('balance overlay', () => {
  const w = solveWorldPose(REST, standing, makeWorldPose());

  it('puts the COM of a symmetric standing body over the midpoint of its feet, near the hips', () => {
    for (const sex of ['male', 'female'] as const) {
      const com = estimateCom(w, sex);
      expect(com[0]).toBeCloseTo(0.5, 6);
      expect(com[2]).toBeCloseTo(-1, 2);
      expect(com[1]).toBeGreaterThan(0.8);
      expect(com[1]).toBeLessThan(1.15);
    }
  });

  it('takes the COP as the feet midpoint on the ground, and θ = 0 when the COM is above it', () => {
    const cop = estimateCop(w);
    expect(cop[1]).toBe(0);
    expect(cop[0]).toBeCloseTo((w.positions[J.leftFoot].x + w.positions[J.rightFoot].x) / 2, 9);
    expect(imbalanceAngle([cop[0], 1, cop[2]], cop)).toBeCloseTo(0, 9);
    expect(imbalanceAngle([cop[0] + 1, 1, cop[2]], cop) * 180 / Math.PI).toBeCloseTo(45, 6);
  });
});
