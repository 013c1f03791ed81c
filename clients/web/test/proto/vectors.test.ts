// The shared golden vectors of proto/vectors/ (also read by the C++ and Python tests).
// EMBODY_PROTO_VECTORS_DIR overrides the folder (used to show that a corrupted copy fails).
import { createHmac } from 'node:crypto';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import {
  decodeClientText, decodeFrame, decodePoseBinary, decodeServerText, encodeFrame,
  encodePoseBinary, parseJoinToken, PROTOCOL_VERSION, type Frame, type PoseMessage,
} from '../../src/proto';

const dir = process.env.EMBODY_PROTO_VECTORS_DIR
  ?? fileURLToPath(new URL('../../../../proto/vectors/', import.meta.url));

interface Vector {
  name: string; file: string; decoder: string; note: string;
  expect?: unknown; error?: string; canonical?: boolean;
  hmac_key?: string; hmac_sha256_hex?: string;
}
const index = JSON.parse(readFileSync(join(dir, 'index.json'), 'utf8')) as {
  protocol_version: number; vectors: Vector[];
};
const load = (file: string) => new Uint8Array(readFileSync(join(dir, file)));

function decode(decoder: string, bytes: Uint8Array) {
  switch (decoder) {
    case 'pose_binary': return decodePoseBinary(bytes);
    case 'frame': return decodeFrame(bytes);
    case 'client_text': return decodeClientText(bytes);
    case 'server_text': return decodeServerText(bytes);
    case 'token': return parseJoinToken(new TextDecoder().decode(bytes));
    default: throw new Error(`unknown decoder ${decoder}`);
  }
}

/** Deep equality; numbers within 1e-6 relative (float32 values are written in shortest form). */
function near(actual: unknown, expected: unknown, path: string): string | null {
  if (typeof expected === 'number') {
    if (typeof actual !== 'number') return `${path}: ${String(actual)} is not a number`;
    return Math.abs(actual - expected) <= 1e-6 * Math.max(1, Math.abs(expected))
      ? null : `${path}: ${actual} != ${expected}`;
  }
  if (Array.isArray(expected)) {
    if (!Array.isArray(actual) || actual.length !== expected.length) return `${path}: length`;
    for (let i = 0; i < expected.length; ++i) {
      const e = near(actual[i], expected[i], `${path}[${i}]`);
      if (e) return e;
    }
    return null;
  }
  if (expected !== null && typeof expected === 'object') {
    if (actual === null || typeof actual !== 'object') return `${path}: not an object`;
    const a = actual as Record<string, unknown>;
    const e = expected as Record<string, unknown>;
    const ak = Object.keys(a).filter((k) => a[k] !== undefined).sort();
    const ek = Object.keys(e).sort();
    if (ak.join() !== ek.join()) return `${path}: keys ${ak} vs ${ek}`;
    for (const k of ek) {
      const r = near(a[k], e[k], `${path}.${k}`);
      if (r) return r;
    }
    return null;
  }
  return actual === expected ? null : `${path}: ${String(actual)} != ${String(expected)}`;
}

describe('golden vectors', () => {
  it('index is for this protocol version', () => {
    expect(index.protocol_version).toBe(PROTOCOL_VERSION);
    expect(index.vectors.length).toBeGreaterThan(60);
  });

  for (const v of index.vectors) {
    it(`${v.name}: ${v.error ?? 'decodes'}`, () => {
      const bytes = load(v.file);
      const r = decode(v.decoder, bytes);
      if (v.error) {
        expect(r.ok ? 'none' : r.error).toBe(v.error);
        return;
      }
      if (!r.ok) throw new Error(`${v.name}: decode failed with ${r.error}`);
      expect(near(r.value, v.expect, v.name)).toBeNull();
      if (v.canonical && v.decoder === 'pose_binary') {
        expect(encodePoseBinary(r.value as PoseMessage)).toEqual(bytes);
      }
      if (v.canonical && v.decoder === 'frame') {
        expect(encodeFrame(r.value as Frame)).toEqual(bytes);
      }
    });
  }

  it('token_valid carries the HMAC-SHA256 of its signing input', () => {
    const v = index.vectors.find((x) => x.name === 'token_valid')!;
    const r = parseJoinToken(new TextDecoder().decode(load(v.file)));
    if (!r.ok) throw new Error(r.error);
    const mac = createHmac('sha256', v.hmac_key!).update(r.value.signing_input).digest();
    expect(mac.toString('hex')).toBe(v.hmac_sha256_hex);
    expect(mac.toString('base64url')).toBe(r.value.signature);
  });

  it('the binary pose and its JSON form decode to the same value', () => {
    const a = decodePoseBinary(load('pose_binary_all_devices.bin'));
    const b = decodeClientText(load('pose_json_all_devices.txt'));
    if (!a.ok || !b.ok) throw new Error('decode failed');
    expect(near(a.value, b.value, 'pose')).toBeNull();
  });
});
