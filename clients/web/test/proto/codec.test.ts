// Behaviour of the TypeScript codec beyond the shared vectors.
import { describe, expect, it } from 'vitest';
import {
  AVATAR_BASE_BYTES, base64urlDecode, base64urlEncode, closeIsRetryable, CloseCode,
  decodeClientText, decodeFrame, decodePoseBinary, decodeServerText, dequantizeRotation,
  encodeFrame, encodePoseBinary, encodeText, formatJoinToken, makeJoin, measureAvatar, parseJoinToken,
  quantizeRotation, type AvatarState, type PoseMessage, type Quat,
} from '../../src/proto';

const angleDeg = (a: Quat, b: Quat) =>
  (2 * Math.acos(Math.min(1, Math.abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]))) * 180) /
  Math.PI;

function randomQuat(rand: () => number): Quat {
  const c = [rand() - 0.5, rand() - 0.5, rand() - 0.5, rand() - 0.5];
  const n = Math.hypot(...c);
  return c.map((x) => x / n) as Quat;
}

function lcg(seed: number) {
  let s = seed;
  return () => ((s = (s * 1664525 + 1013904223) % 4294967296) / 4294967296);
}

describe('binary pose', () => {
  it('round-trips exactly for float32 values', () => {
    const pose: PoseMessage = {
      type: 'pose', seq: 7, t: 1.5,
      hmd: { p: [0, 1.5, 0], q: [0, 0, 0, 1] },
      right: { p: [0.25, 1, -0.5], q: [0.5, 0.5, 0.5, 0.5] },
    };
    const bytes = encodePoseBinary(pose);
    expect(bytes.length).toBe(100);
    const r = decodePoseBinary(bytes);
    expect(r.ok && r.value).toEqual(pose);
  });

  it('refuses to encode a non-unit quaternion', () => {
    expect(() => encodePoseBinary({ type: 'pose', seq: 1, t: 0, hmd: { p: [0, 1, 0], q: [0, 0, 0, 2] } }))
      .toThrow(RangeError);
  });
});

describe('frame', () => {
  it('is 93 bytes per avatar for 22 joints and round-trips within the bounds', () => {
    const rand = lcg(1);
    const avatar: AvatarState = {
      id: 3, last_seq: 9, root: [1.234, 0.95, -2.5],
      rotations: Array.from({ length: 22 }, () => randomQuat(rand)), feet: [1, 0],
    };
    const bytes = encodeFrame({ type: 'frame', tick: 5, t: 0.25, avatars: [avatar] });
    expect(bytes.length).toBe(16 + AVATAR_BASE_BYTES);
    const r = decodeFrame(bytes);
    if (!r.ok) throw new Error(r.error);
    const back = r.value.avatars[0];
    expect(back.id).toBe(3);
    expect(back.feet).toEqual([1, 0]);
    back.root.forEach((c, i) => expect(Math.abs(c - avatar.root[i])).toBeLessThanOrEqual(0.0005));
    back.rotations.forEach((q, j) => expect(angleDeg(q, avatar.rotations[j])).toBeLessThan(0.56));
  });

  it('quantises rotations within 0.56 degrees', () => {
    const rand = lcg(2);
    let worst = 0;
    for (let i = 0; i < 20000; ++i) {
      const q = randomQuat(rand);
      const r = dequantizeRotation(quantizeRotation(q));
      if (!r.ok) throw new Error(r.error);
      worst = Math.max(worst, angleDeg(q, r.value));
    }
    expect(worst).toBeLessThan(0.56);
  });

  it('measures each avatar as the bytes it encodes to, and decodes every optional part back', () => {
    const base: AvatarState = {
      id: 2, last_seq: 4, root: [0, 1, 0], rotations: Array.from({ length: 22 }, () => [0, 0, 0, 1] as Quat),
      feet: [2, 1],
    };
    const variants: AvatarState[] = [
      base,
      { ...base, step_progress: [0.5, 1] },
      { ...base, com: [0.1, 0.9, 0], cop: [0, 0, 0.2] },
      { ...base, step_progress: [0, 0.25], com: [0.1, 0.9, 0], cop: [0, 0, 0.2] },
    ];
    const bytes = encodeFrame({ type: 'frame', tick: 7, t: 2, avatars: variants });
    expect(bytes.length).toBe(16 + variants.reduce((n, a) => n + measureAvatar(a), 0));
    expect(variants.map(measureAvatar)).toEqual([AVATAR_BASE_BYTES, AVATAR_BASE_BYTES + 2,
      AVATAR_BASE_BYTES + 12, AVATAR_BASE_BYTES + 14]);
    const r = decodeFrame(bytes);
    if (!r.ok) throw new Error(r.error);
    expect(r.value.avatars.map((a) => [a.feet, a.step_progress, a.com])).toEqual([
      [[2, 1], undefined, undefined],
      [[2, 1], [128 / 255, 1], undefined],
      [[2, 1], undefined, [0.1, 0.9, 0]],
      [[2, 1], [0, 64 / 255], [0.1, 0.9, 0]],
    ]);
  });

  it('refuses every truncation of a valid frame', () => {
    const avatar: AvatarState = {
      id: 1, last_seq: 0, root: [0, 1, 0], rotations: Array.from({ length: 22 }, () => [0, 0, 0, 1] as Quat),
      feet: [0, 0], com: [0, 1, 0], cop: [0, 0, 0],
    };
    const bytes = encodeFrame({ type: 'frame', tick: 1, t: 0, avatars: [avatar] });
    for (let n = 0; n < bytes.length; ++n) expect(decodeFrame(bytes.subarray(0, n)).ok).toBe(false);
  });
});

describe('text', () => {
  it('join built by makeJoin decodes to itself', () => {
    const j = makeJoin('lobby', 'Zoë', { sex: 'female', mass_kg: 60 });
    const r = decodeClientText(encodeText(j));
    expect(r.ok && r.value).toEqual(j);
  });

  it('counts the limit in UTF-8 bytes', () => {
    const name = 'é'.repeat(33); // 66 bytes > 64
    const r = decodeClientText(encodeText(makeJoin('lobby', name, { sex: 'male', mass_kg: 70 })));
    expect(r.ok ? 'none' : r.error).toBe('out_of_range');
  });

  it('never throws on garbage', () => {
    for (const s of ['', '{', 'null', '[]', '{"type":null}', '{"type":"pose","seq":1,"t":1,"hmd":[]}']) {
      expect(decodeClientText(s).ok).toBe(false);
      expect(decodeServerText(s).ok).toBe(false);
    }
  });
});

describe('tokens and close codes', () => {
  it('formats and parses a token', () => {
    const mac = Uint8Array.from({ length: 32 }, (_, i) => i * 7);
    const r = parseJoinToken(formatJoinToken('room_1', 'alice', 1893456000, mac));
    if (!r.ok) throw new Error(r.error);
    expect(r.value.signing_input).toBe('embody-join-v1|room_1|alice|1893456000');
    expect(base64urlDecode(r.value.signature)).toEqual(mac);
  });

  it('base64url round-trips every length', () => {
    for (let n = 0; n < 40; ++n) {
      const bytes = Uint8Array.from({ length: n }, (_, i) => (i * 37 + 250) & 255);
      expect(base64urlDecode(base64urlEncode(bytes))).toEqual(bytes);
    }
  });

  it('retries the close codes every client retries (proto/spec/wire.json), and not the others', () => {
    for (const code of [1001, 1006, 1011, 4100, 4101, 4102, 4103, 4200, 4299, 4902]) {
      expect(closeIsRetryable(code), String(code)).toBe(true);
    }
    for (const code of [1000, 1002, 1007, 1008, 1009, 4000, 4001, 4007, 4008, 4099, 4900, 4901]) {
      expect(closeIsRetryable(code), String(code)).toBe(false);
    }
    expect(closeIsRetryable(CloseCode.BadToken)).toBe(false);
    expect(closeIsRetryable(CloseCode.GoingAway)).toBe(true);
  });
});
