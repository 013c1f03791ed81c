import { describe, expect, it } from 'vitest';
import { Quaternion, Vector3 } from 'three';
import { ScriptedPoseSource, WebXRPoseSource } from '../../src/pose/source';

describe('ScriptedPoseSource', () => {
  const src = new ScriptedPoseSource({ center: [1, -2], radiusM: 1.5, speedMps: 0.6, eyeHeightM: 1.6 });

  it('walks a circle of the given radius at eye height with unit quaternions', () => {
    for (const t of [0, 1, 2.5, 7]) {
      const p = src.poseAt(t);
      const [x, y, z] = p.hmd!.position;
      expect(Math.hypot(x - 1, z + 2)).toBeCloseTo(1.5, 6);
      expect(Math.abs(y - 1.6)).toBeLessThan(0.02);
      for (const d of [p.hmd!, p.left!, p.right!]) expect(Math.hypot(...d.orientation)).toBeCloseTo(1, 9);
    }
  });

  it('looks along the direction of travel (HMD forward is −Z turned by its orientation)', () => {
    const dt = 0.01;
    const a = src.poseAt(3), b = src.poseAt(3 + dt);
    const vel = new Vector3(...b.hmd!.position).sub(new Vector3(...a.hmd!.position)).setY(0).normalize();
    const fwd = new Vector3(0, 0, -1).applyQuaternion(new Quaternion(...a.hmd!.orientation));
    expect(fwd.dot(vel)).toBeGreaterThan(0.999);
  });

  it('keeps the right controller on the user\'s right and both below the head', () => {
    const p = src.poseAt(2);
    const q = new Quaternion(...p.hmd!.orientation);
    const right = new Vector3(1, 0, 0).applyQuaternion(q);
    const head = new Vector3(...p.hmd!.position);
    expect(new Vector3(...p.right!.position).sub(head).dot(right)).toBeGreaterThan(0.1);
    expect(new Vector3(...p.left!.position).sub(head).dot(right)).toBeLessThan(-0.1);
    expect(p.right!.position[1]).toBeLessThan(head.y - 0.4);
  });
});

describe('WebXRPoseSource', () => {
  const rigid = (p: [number, number, number], q: [number, number, number, number]) => ({
    transform: { position: { x: p[0], y: p[1], z: p[2] }, orientation: { x: q[0], y: q[1], z: q[2], w: q[3] } },
    emulatedPosition: false,
  });
  const grips = { left: { id: 'gl' }, right: { id: 'gr' } };
  const fakeFrame = (withLeft: boolean) => ({
    session: {
      inputSources: [
        { handedness: 'right', gripSpace: grips.right },
        ...(withLeft ? [{ handedness: 'left', gripSpace: grips.left }] : []),
        { handedness: 'none', gripSpace: { id: 'gaze' } }, // gaze/transient input: ignored
      ],
    },
    getViewerPose: () => rigid([0.1, 1.6, -0.2], [0, 0.7071068, 0, 0.7071068]),
    getPose: (space: { id: string }) => (space.id === 'gl' ? rigid([-0.3, 1, -0.4], [0, 0, 0, 1]) : space.id === 'gr' ? rigid([0.3, 1.1, -0.4], [0, 0, 0, 1]) : null),
  });

  it('emits the HMD from the viewer pose and each controller from its grip space, in the local-floor space', () => {
    const src = new WebXRPoseSource();
    const got: unknown[] = [];
    src.start((p) => got.push(p));
    src.onXRFrame(fakeFrame(true) as unknown as XRFrame, {} as XRReferenceSpace);
    expect(got).toHaveLength(1);
    const p = src.latest()!;
    expect(p.hmd).toEqual({ position: [0.1, 1.6, -0.2], orientation: [0, 0.7071068, 0, 0.7071068] });
    expect(p.left!.position).toEqual([-0.3, 1, -0.4]);
    expect(p.right!.position).toEqual([0.3, 1.1, -0.4]);
  });

  it('marks an untracked controller as absent (sent invalid), and stops emitting after stop()', () => {
    const src = new WebXRPoseSource();
    let n = 0;
    src.start(() => n++);
    src.onXRFrame(fakeFrame(false) as unknown as XRFrame, {} as XRReferenceSpace);
    expect(src.latest()!.left).toBeNull();
    expect(src.latest()!.right).not.toBeNull();
    src.stop();
    src.onXRFrame(fakeFrame(true) as unknown as XRFrame, {} as XRReferenceSpace);
    expect(n).toBe(1);
  });
});
