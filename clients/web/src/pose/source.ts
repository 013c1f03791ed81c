// Where the three tracked poses come from. The connection streams whatever a PoseSource emits as
// binary pose messages; the renderer reads latest() to draw the user's own head and hands from
// local tracking (so they never lag behind the server's frames).
import type { DevicePose, Quat, TrackedPose, Vec3 } from '../body/types';

export interface PoseSource {
  readonly kind: 'webxr' | 'scripted';
  /** Starts emitting; `onPose` is called at the source's rate (the device rate for WebXR). */
  start(onPose: (pose: TrackedPose) => void): void;
  stop(): void;
  /** The most recent sample, or null before the first. */
  latest(): TrackedPose | null;
}

export function yawQuat(yaw: number): Quat {
  return [0, Math.sin(yaw / 2), 0, Math.cos(yaw / 2)];
}

/** Rotates v by a yaw about +Y. */
function yawRotate(yaw: number, v: Vec3): Vec3 {
  const c = Math.cos(yaw), s = Math.sin(yaw);
  return [c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]];
}

export interface ScriptedOptions {
  /** Centre of the circle (world, m). */
  center?: [number, number];
  radiusM?: number;
  speedMps?: number;
  eyeHeightM?: number;
  rateHz?: number;
  now?: () => number;
}

/**
 * A headset user walking a circle, looking along the path, hands
 * at the sides swinging a little. For tests (`?scripted=1`) and demos without a headset.
 */
export class ScriptedPoseSource implements PoseSource {
  readonly kind = 'scripted' as const;
  private timer: ReturnType<typeof setInterval> | null = null;
  private last: TrackedPose | null = null;
  private readonly o: Required<ScriptedOptions>;
  private t0 = 0;

  constructor(options: ScriptedOptions = {}) {
    this.o = {
      center: options.center ?? [0, 0],
      radiusM: options.radiusM ?? 1.2,
      speedMps: options.speedMps ?? 0.5,
      eyeHeightM: options.eyeHeightM ?? 1.62,
      rateHz: options.rateHz ?? 72,
      now: options.now ?? (() => performance.now() / 1000),
    };
  }

  /** The pose at `t` seconds after start (pure: used by the tests). */
  poseAt(t: number, timeS = t): TrackedPose {
    const { center, radiusM, speedMps, eyeHeightM } = this.o;
    const theta = (speedMps / radiusM) * t;
    // Moving with increasing θ the direction of travel is (−sin θ, 0, cos θ); the HMD forward
    // (−Z turned by a yaw ψ about +Y) equals it for ψ = π − θ.
    const head: Vec3 = [center[0] + radiusM * Math.cos(theta), eyeHeightM + 0.015 * Math.sin(4 * theta * radiusM / 0.7), center[1] + radiusM * Math.sin(theta)];
    const yaw = Math.PI - theta;
    const q = yawQuat(yaw);
    const swing = 0.12 * Math.sin(speedMps * t * 2 * Math.PI / 1.1);
    const hand = (side: 1 | -1): DevicePose => {
      const off = yawRotate(yaw, [0.22 * side, -0.62, -0.08 - swing * side]);
      return { position: [head[0] + off[0], head[1] + off[1], head[2] + off[2]], orientation: q };
    };
    return { timeS, hmd: { position: head, orientation: q }, left: hand(-1), right: hand(1) };
  }

  start(onPose: (pose: TrackedPose) => void): void {
    this.stop();
    this.t0 = this.o.now();
    const tick = () => {
      const now = this.o.now();
      this.last = this.poseAt(now - this.t0, now);
      onPose(this.last);
    };
    tick();
    this.timer = setInterval(tick, 1000 / this.o.rateHz);
  }

  stop(): void {
    if (this.timer !== null) clearInterval(this.timer);
    this.timer = null;
  }

  latest(): TrackedPose | null {
    return this.last;
  }
}

/**
 * WebXR: HMD from the viewer pose, controllers from their grip spaces, all in the session's
 * `local-floor` reference space (= the protocol's world space). Driven by the XR frame loop:
 * the renderer calls onXRFrame() once per device frame.
 */
export class WebXRPoseSource implements PoseSource {
  readonly kind = 'webxr' as const;
  private onPose: ((pose: TrackedPose) => void) | null = null;
  private last: TrackedPose | null = null;

  start(onPose: (pose: TrackedPose) => void): void {
    this.onPose = onPose;
  }

  stop(): void {
    this.onPose = null;
  }

  latest(): TrackedPose | null {
    return this.last;
  }

  onXRFrame(frame: XRFrame, space: XRReferenceSpace): void {
    const viewer = frame.getViewerPose(space);
    const pose: TrackedPose = { timeS: performance.now() / 1000, hmd: null, left: null, right: null };
    // An emulated position (3-DoF headset, tracking lost) is still the runtime's best estimate.
    if (viewer) pose.hmd = toDevice(viewer.transform);
    for (const source of frame.session.inputSources) {
      if (!source.gripSpace || (source.handedness !== 'left' && source.handedness !== 'right')) continue;
      const grip = frame.getPose(source.gripSpace, space);
      if (grip) pose[source.handedness] = toDevice(grip.transform);
    }
    this.last = pose;
    this.onPose?.(pose);
  }
}

function toDevice(t: XRRigidTransform): DevicePose {
  const p = t.position, o = t.orientation;
  return { position: [p.x, p.y, p.z], orientation: [o.x, o.y, o.z, o.w] };
}
