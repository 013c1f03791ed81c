// src/proto/wire.ts and src/body/segment_masses.ts are generated from proto/spec/*.json by
// proto/tools/gen_wire.py: the committed files must be exactly what the generator makes today, so
// an edit to a spec without regenerating fails here (and in ctest and pytest).
import { spawnSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import { CloseCode, JOINT_NAMES, JOINT_PARENTS, MAX_CLIENT_MESSAGE_BYTES } from '../../src/proto';

const root = fileURLToPath(new URL('../../../../', import.meta.url));
const generator = `${root}proto/tools/gen_wire.py`;
const spec = JSON.parse(readFileSync(`${root}proto/spec/wire.json`, 'utf8'));

function generated(path: string): string {
  const r = spawnSync('python3', [generator, '--print', path], { encoding: 'utf8' });
  expect(r.status, r.stderr).toBe(0);
  return r.stdout;
}

describe('wire constants', () => {
  for (const path of ['clients/web/src/proto/wire.ts', 'clients/web/src/body/segment_masses.ts']) {
    it(`${path} is what proto/tools/gen_wire.py makes from proto/spec`, () => {
      expect(readFileSync(`${root}${path}`, 'utf8')).toBe(generated(path));
    });
  }

  it('carry the spec values the codec uses', () => {
    const limit = spec.limits.constants.find((c: { name: string }) => c.name === 'max_client_message_bytes');
    expect(MAX_CLIENT_MESSAGE_BYTES).toBe(limit.value);
    expect(JOINT_NAMES).toEqual(spec.humanoid.joints.map((j: { name: string }) => j.name));
    expect(JOINT_PARENTS[JOINT_NAMES.indexOf('leftHand')]).toBe(JOINT_NAMES.indexOf('leftLowerArm'));
    expect(CloseCode.IdleTimeout).toBe(4902);
  });
});
