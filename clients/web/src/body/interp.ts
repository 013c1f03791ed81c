// Interpolation between server frames and the jitter buffer (docs/web-client.md, "Interpolation").
//
// Frames carry the server's tick time. The buffer estimates the offset between the local clock and
// the server's (the smallest arrival − server_time seen over a sliding window, i.e. the fastest
// delivery) and renders at
//     render_time = now − offset − delay,   delay = delayTicks / tick_rate   (default 2 ticks)
// so that, with ordinary network jitter, two frames bracket render_time. Root positions are lerped,
// rotations slerped (shortest arc), COM/COP lerped; foot states and step progress switch at the
// midpoint. Past the newest frame the pose holds (no extrapolation) and an underrun is counted.
import { Quaternion } from 'three';
import type { BodyFrame, BodyState, Quat, Vec3 } from './types';

const qa = new Quaternion();
const qb = new Quaternion();

export function lerpVec3(a: Vec3, b: Vec3, t: number): Vec3 {
  return [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t];
}

/** Shortest-arc slerp of x, y, z, w quaternions. */
export function slerpQuat(a: Quat, b: Quat, t: number): Quat {
  qa.set(a[0], a[1], a[2], a[3]);
  qb.set(b[0], b[1], b[2], b[3]);
  qa.slerp(qb, t); // three's slerp takes the shorter arc (flips b when dot < 0)
  return [qa.x, qa.y, qa.z, qa.w];
}

export function interpolateBody(a: BodyState, b: BodyState, t: number): BodyState {
  if (t <= 0) return a;
  if (t >= 1) return b;
  const near = t < 0.5 ? a : b;
  const out: BodyState = {
    id: b.id,
    lastSeq: near.lastSeq,
    root: lerpVec3(a.root, b.root, t),
    rotations: a.rotations.map((q, i) => slerpQuat(q, b.rotations[i], t)),
    feet: near.feet,
    stepProgress: near.stepProgress,
  };
  if (a.com && b.com) out.com = lerpVec3(a.com, b.com, t);
  else if (near.com) out.com = near.com;
  if (a.cop && b.cop) out.cop = lerpVec3(a.cop, b.cop, t);
  else if (near.cop) out.cop = near.cop;
  return out;
}

export interface JitterOptions {
  /** Render this many ticks behind the newest frame's time (default 2). */
  delayTicks?: number;
  /** Frames kept (default 32). */
  capacity?: number;
  /** Window for the clock offset estimate, seconds (default 2). */
  offsetWindowS?: number;
}

export interface JitterSample {
  renderTimeS: number;
  /** Interpolated bodies by avatar id. */
  bodies: Map<number, BodyState>;
  /** True when render time was past the newest frame (the pose is held). */
  underrun: boolean;
}

export class JitterBuffer {
  readonly delayTicks: number;
  private readonly capacity: number;
  private readonly offsetWindowS: number;
  private tickHz = 60;
  private frames: BodyFrame[] = [];
  private deltas: { arrivalS: number; delta: number }[] = [];
  private offset = NaN;
  underruns = 0;

  constructor(options: JitterOptions = {}) {
    this.delayTicks = options.delayTicks ?? 2;
    this.capacity = options.capacity ?? 32;
    this.offsetWindowS = options.offsetWindowS ?? 2;
  }

  setTickRate(hz: number): void {
    if (hz > 0) this.tickHz = hz;
  }

  get delayS(): number {
    return this.delayTicks / this.tickHz;
  }

  /** Local minus server clock, seconds (NaN before the first frame). */
  get clockOffsetS(): number {
    return this.offset;
  }

  get size(): number {
    return this.frames.length;
  }

  newest(): BodyFrame | undefined {
    return this.frames[this.frames.length - 1];
  }

  clear(): void {
    this.frames = [];
    this.deltas = [];
    this.offset = NaN;
  }

  /** Adds a frame received at local time `arrivalS` (seconds). Out-of-order or duplicate frames are dropped. */
  push(frame: BodyFrame, arrivalS: number): boolean {
    const newest = this.newest();
    if (newest && frame.serverTimeS <= newest.serverTimeS) {
      // A server restart starts time over: a big step back resets the buffer.
      if (newest.serverTimeS - frame.serverTimeS > 1) this.clear();
      else return false;
    }
    this.frames.push(frame);
    if (this.frames.length > this.capacity) this.frames.shift();
    this.deltas.push({ arrivalS, delta: arrivalS - frame.serverTimeS });
    while (this.deltas.length > 1 && arrivalS - this.deltas[0].arrivalS > this.offsetWindowS) this.deltas.shift();
    let min = Infinity;
    for (const d of this.deltas) min = Math.min(min, d.delta);
    this.offset = min;
    return true;
  }

  /** The interpolated bodies for local time `nowS`, or null before any frame. */
  sample(nowS: number): JitterSample | null {
    const n = this.frames.length;
    if (n === 0) return null;
    const renderTimeS = nowS - this.offset - this.delayS;
    const bodies = new Map<number, BodyState>();
    const first = this.frames[0];
    const last = this.frames[n - 1];
    if (renderTimeS >= last.serverTimeS) {
      for (const b of last.bodies) bodies.set(b.id, b);
      const underrun = renderTimeS > last.serverTimeS + 0.5 / this.tickHz;
      if (underrun) this.underruns++;
      return { renderTimeS, bodies, underrun };
    }
    if (renderTimeS <= first.serverTimeS) {
      for (const b of first.bodies) bodies.set(b.id, b);
      return { renderTimeS, bodies, underrun: false };
    }
    let i = n - 2;
    while (i > 0 && this.frames[i].serverTimeS > renderTimeS) i--;
    const a = this.frames[i];
    const b = this.frames[i + 1];
    const t = (renderTimeS - a.serverTimeS) / (b.serverTimeS - a.serverTimeS);
    const inA = new Map<number, BodyState>();
    for (const body of a.bodies) inA.set(body.id, body);
    for (const body of b.bodies) {
      const prev = inA.get(body.id);
      bodies.set(body.id, prev ? interpolateBody(prev, body, t) : body);
    }
    // An avatar that left in b disappears from b on; before the midpoint it still shows.
    if (t < 0.5) for (const [id, body] of inA) if (!bodies.has(id)) bodies.set(id, body);
    return { renderTimeS, bodies, underrun: false };
  }
}
