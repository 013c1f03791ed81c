import { describe, expect, it } from 'vitest';
import { Quaternion } from 'three';
import { JitterBuffer, interpolateBody, lerpVec3, slerpQuat } from '../../src/body/interp';
import type { BodyFrame, BodyState, Quat, Vec3 } from '../../src/body/types';

const ID: Quat = [0, 0, 0, 1];
const yaw = (a: number): Quat => [0, Math.sin(a / 2), 0, Math.cos(a / 2)];
function body(id: number, root: Vec3, hipsYaw = 0, feet: [number, number] = [0, 0]): BodyState {
  const rotations = Array(22).fill(ID);
  rotations[0] = yaw(hipsYaw);
  return { id, lastSeq: 0, root, rotations, feet };
}
function frame(tick: number, hz: number, bodies: BodyState[]): BodyFrame {
  return { tick, serverTimeS: tick / hz, bodies };
}
const angle = (q: Quat) => 2 * Math.atan2(q[1], q[3]); // yaw of a pure-yaw quaternion

describe('interpolation', () => {
  it('lerps positions', () => {
    expect(lerpVec3([0, 0, 0], [2, 4, -2], 0.25)).toEqual([0.5, 1, -0.5]);
  });

  it('slerps rotations at constant angular speed', () => {
    const q = slerpQuat(yaw(0), yaw(Math.PI / 2), 0.5);
    expect(angle(q)).toBeCloseTo(Math.PI / 4, 6);
    const n = Math.hypot(...q);
    expect(n).toBeCloseTo(1, 9);
  });

  it('takes the short way round when the quaternions are in opposite hemispheres', () => {
    const a = yaw(0);
    const b = yaw(0.2).map((c) => -c) as Quat; // same rotation as yaw(0.2), negated
    const q = slerpQuat(a, b, 0.5);
    const r = new Quaternion(...q);
    expect(r.angleTo(new Quaternion(...yaw(0.1)))).toBeLessThan(1e-6);
  });

  it('interpolates a body, switching foot states at the midpoint', () => {
    const a = body(1, [0, 1, 0], 0, [0, 0]);
    const b = body(1, [1, 1, 0], 1, [1, 0]);
    const m = interpolateBody(a, b, 0.25);
    expect(m.root[0]).toBeCloseTo(0.25, 9);
    expect(angle(m.rotations[0])).toBeCloseTo(0.25, 6);
    expect(m.feet).toEqual([0, 0]);
    expect(interpolateBody(a, b, 0.75).feet).toEqual([1, 0]);
  });
});

describe('JitterBuffer', () => {
  const hz = 60;
  it('renders two ticks behind the newest frame when frames arrive on time', () => {
    const jb = new JitterBuffer({ delayTicks: 2 });
    jb.setTickRate(hz);
    const latency = 0.005;
    for (let tick = 0; tick <= 10; tick++) jb.push(frame(tick, hz, [body(1, [tick * 0.1, 1, 0])]), tick / hz + latency);
    const now = 10 / hz + latency; // the moment frame 10 arrived
    const s = jb.sample(now)!;
    expect(s.renderTimeS).toBeCloseTo(8 / hz, 9);
    expect(s.bodies.get(1)!.root[0]).toBeCloseTo(0.8, 6);
    expect(s.underrun).toBe(false);
    // half a tick later: halfway between frames 8 and 9
    const h = jb.sample(now + 0.5 / hz)!;
    expect(h.bodies.get(1)!.root[0]).toBeCloseTo(0.85, 6);
  });

  it('is smooth under jitter: the rendered position never goes backwards', () => {
    const jb = new JitterBuffer({ delayTicks: 2 });
    jb.setTickRate(hz);
    let seed = 3;
    const rnd = () => ((seed = (seed * 48271) % 2147483647) / 2147483647);
    const arrivals: { t: number; f: BodyFrame }[] = [];
    for (let tick = 0; tick < 240; tick++) {
      arrivals.push({ t: tick / hz + 0.01 + rnd() * 0.012, f: frame(tick, hz, [body(1, [tick / hz, 1, 0])]) }); // up to 12 ms jitter (< 1 tick)
    }
    arrivals.sort((a, b) => a.t - b.t);
    let next = 0;
    let prev = -Infinity;
    let underruns = 0;
    for (let t = 0.05; t < 239 / hz; t += 1 / 144) { // a 144 Hz display
      while (next < arrivals.length && arrivals[next].t <= t) jb.push(arrivals[next].f, arrivals[next++].t);
      const s = jb.sample(t);
      if (!s) continue;
      const x = s.bodies.get(1)!.root[0];
      expect(x).toBeGreaterThanOrEqual(prev - 1e-9);
      prev = x;
      if (s.underrun) underruns++;
    }
    expect(underruns).toBe(0);
  });

  it('holds the newest pose and counts an underrun when frames stop', () => {
    const jb = new JitterBuffer({ delayTicks: 2 });
    jb.setTickRate(hz);
    for (let tick = 0; tick < 5; tick++) jb.push(frame(tick, hz, [body(1, [tick, 1, 0])]), tick / hz);
    const s = jb.sample(1.0)!;
    expect(s.bodies.get(1)!.root[0]).toBe(4);
    expect(s.underrun).toBe(true);
    expect(jb.underruns).toBe(1);
  });

  it('drops late duplicates and resets when server time jumps back (restart)', () => {
    const jb = new JitterBuffer();
    jb.setTickRate(hz);
    expect(jb.push(frame(10, hz, []), 1)).toBe(true);
    expect(jb.push(frame(9, hz, []), 1.01)).toBe(false);
    expect(jb.push(frame(10, hz, []), 1.02)).toBe(false);
    expect(jb.size).toBe(1);
    expect(jb.push(frame(100, hz, []), 2)).toBe(true);
    expect(jb.push(frame(0, hz, []), 3)).toBe(true); // 100 ticks back: a new server
    expect(jb.size).toBe(1);
  });

  it('shows an avatar that appears mid-interval as it is, and keeps a leaving one until the midpoint', () => {
    const jb = new JitterBuffer({ delayTicks: 0 });
    jb.setTickRate(hz);
    jb.push(frame(0, hz, [body(1, [0, 1, 0])]), 0);
    jb.push(frame(1, hz, [body(2, [5, 1, 0])]), 1 / hz); // offset 0: arrival == server time
    const early = jb.sample(0.25 / hz)!;
    expect([...early.bodies.keys()].sort()).toEqual([1, 2]);
    const late = jb.sample(0.75 / hz)!;
    expect([...late.bodies.keys()]).toEqual([2]);
  });
});
