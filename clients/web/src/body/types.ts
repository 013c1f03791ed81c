// The viewer's own view of the wire data: plain arrays, independent of the codec's classes. The
// adapter in src/net/wire.ts converts the proto codec's decoded messages into these.

export type Vec3 = [number, number, number];
/** Quaternion x, y, z, w (glTF / WebXR order, as on the wire). */
export type Quat = [number, number, number, number];

export type Sex = 'female' | 'male';

export interface Profile {
  sex: Sex;
  massKg: number;
  /** Absent: the server takes it from the HMD at calibration. */
  heightM?: number;
}

export interface AvatarMeta {
  id: number;
  name: string;
  profile: Profile;
  /** 22 rest offsets, each in its parent's space (m); joint 0 relative to the model origin. */
  restOffsets: Vec3[];
  /** The headset's point relative to the head joint, head frame (m), when the server sent it. */
  eyes?: Vec3;
  /** The avatar model its user chose (a URL or a bundled model's name), display only. */
  avatar?: string;
}

export interface BodyState {
  id: number;
  lastSeq: number;
  /** Hips position, world space (m). */
  root: Vec3;
  /** 22 local rotations; joint 0 relative to world (includes the 180° yaw). */
  rotations: Quat[];
  /** [left, right]: 0 planted, 1 stepping, 2 resetting. */
  feet: [number, number];
  stepProgress?: [number, number];
  com?: Vec3;
  cop?: Vec3;
}

export interface BodyFrame {
  tick: number;
  serverTimeS: number;
  bodies: BodyState[];
}

/** One sample of the three tracked devices, world space (WebXR local-floor). */
export interface DevicePose {
  position: Vec3;
  orientation: Quat;
}

export interface TrackedPose {
  /** Client clock, seconds. */
  timeS: number;
  hmd: DevicePose | null;
  left: DevicePose | null;
  right: DevicePose | null;
}
