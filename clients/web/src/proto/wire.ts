// Wire constants, limits, close codes and error names of the Embody protocol, version 1.
// Mirrors proto/include/embody/proto/wire.h; docs/protocol.md is the specification.

export const PROTOCOL_VERSION = 1;
export const ENDPOINT_PATH = '/v1/avatar';
export const SUBPROTOCOL = 'embody.v1';

export const JOINT_COUNT = 22;
/** VRM 1.0 humanoid bone names in wire order. */
export const JOINT_NAMES = [
  'hips', 'spine', 'chest', 'upperChest', 'neck', 'head',
  'leftShoulder', 'leftUpperArm', 'leftLowerArm', 'leftHand',
  'rightShoulder', 'rightUpperArm', 'rightLowerArm', 'rightHand',
  'leftUpperLeg', 'leftLowerLeg', 'leftFoot', 'leftToes',
  'rightUpperLeg', 'rightLowerLeg', 'rightFoot', 'rightToes',
] as const;
/** Parent index of each joint; -1 for hips. */
export const JOINT_PARENTS: readonly number[] = [
  -1, 0, 1, 2, 3, 4, 3, 6, 7, 8, 3, 10, 11, 12, 0, 14, 15, 16, 0, 18, 19, 20,
];
export const DEVICE_NAMES = ['hmd', 'left', 'right'] as const;
export type DeviceName = (typeof DEVICE_NAMES)[number];

export const FootState = { Planted: 0, Stepping: 1, Resetting: 2 } as const;

export const MAX_CLIENT_MESSAGE_BYTES = 4096;
export const MAX_SERVER_MESSAGE_BYTES = 256 * 1024;
export const MAX_AVATARS_PER_FRAME = 64;
export const MAX_NAME_BYTES = 64;
export const MAX_IDENTIFIER_BYTES = 64;
export const MAX_TOKEN_BYTES = 512;
export const MAX_ERROR_MESSAGE_BYTES = 256;
export const MAX_POSE_RATE_HZ = 120;
export const MIN_TICK_RATE_HZ = 30;
export const MAX_TICK_RATE_HZ = 120;
export const MAX_POSITION_ABS_M = 32;
export const UNIT_QUATERNION_TOLERANCE = 1e-3;
export const MAX_REST_OFFSET_ABS_M = 2;
export const MIN_MASS_KG = 20;
export const MAX_MASS_KG = 300;
export const MIN_HEIGHT_M = 1;
export const MAX_HEIGHT_M = 2.5;

export const BinaryType = { Pose: 1, Frame: 2 } as const;
export const POSE_BINARY_BYTES = 100;
export const FRAME_HEADER_BYTES = 16;
export const AVATAR_BASE_BYTES = 93;
export const ROTATION_COMPONENT_BITS = 9;
export const ROTATION_BITS = 2 + 3 * ROTATION_COMPONENT_BITS;

/** Stable decode error names, identical in C++ (to_string(DecodeError)) and Python. */
export type DecodeError =
  | 'truncated' | 'oversized' | 'trailing_bytes' | 'bad_version' | 'unknown_type'
  | 'unexpected_type' | 'not_finite' | 'non_unit_quaternion' | 'out_of_range' | 'bad_json'
  | 'missing_field' | 'wrong_field_type' | 'bad_token';

export type Result<T> = { ok: true; value: T } | { ok: false; error: DecodeError };

export const ERROR_CODES = [
  'bad_message', 'not_joined', 'already_joined', 'bad_pose', 'rate_limited', 'room_full',
  'bad_token', 'bad_version', 'internal',
] as const;
export type ErrorCode = (typeof ERROR_CODES)[number];

/** WebSocket close codes: 4000–4099 client error, 4100–4199 overload, 4200–4299 server error,
 * 4900–4999 normal. */
export const CloseCode = {
  Normal: 1000, GoingAway: 1001, PolicyViolation: 1008, MessageTooBig: 1009, InternalError: 1011,
  ProtocolError: 4000, BadToken: 4001, BadOrigin: 4002, TokenExpired: 4003,
  UnsupportedVersion: 4004, NotJoined: 4005, AlreadyJoined: 4006, InvalidInput: 4007,
  RateLimited: 4100, SlowConsumer: 4101, RoomFull: 4102, ServerFull: 4103,
  ServerError: 4200,
  Left: 4900, Replaced: 4901, IdleTimeout: 4902,
} as const;

/** Whether reconnecting makes sense after a close with this code. */
export function closeIsRetryable(code: number): boolean {
  if (code >= 4000 && code < 4100) return false;
  if (code === CloseCode.Left || code === CloseCode.Replaced) return false;
  return true;
}
