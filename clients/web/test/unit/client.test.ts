// EmbodyClient against a fake WebSocket: the join handshake, what is (not) sent before the welcome,
// frames into the jitter buffer, own-pose latency from last_seq, leave, and reconnect on a
// retryable close.
import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import * as proto from '../../src/proto';
import { EmbodyClient } from '../../src/net/client';
import { ScriptedPoseSource } from '../../src/pose/source';

class FakeSocket {
  static readonly CONNECTING = 0;
  static readonly OPEN = 1;
  static readonly CLOSING = 2;
  static readonly CLOSED = 3;
  static all: FakeSocket[] = [];
  readyState = FakeSocket.CONNECTING;
  binaryType = 'blob';
  sent: (string | Uint8Array)[] = [];
  onopen: (() => void) | null = null;
  onmessage: ((ev: { data: unknown; timeStamp: number }) => void) | null = null;
  onclose: ((ev: { code: number; reason: string }) => void) | null = null;
  onerror: (() => void) | null = null;
  constructor(readonly url: string, readonly protocol: string) {
    FakeSocket.all.push(this);
  }
  send(data: string | Uint8Array) {
    this.sent.push(data);
  }
  close(code = 1000) {
    this.readyState = FakeSocket.CLOSED;
    void code;
  }
  // test side
  open() {
    this.readyState = FakeSocket.OPEN;
    this.onopen?.();
  }
  receive(data: string | Uint8Array) {
    const payload = typeof data === 'string' ? data : data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
    this.onmessage?.({ data: payload, timeStamp: 0 });
  }
  drop(code: number) {
    this.readyState = FakeSocket.CLOSED;
    this.onclose?.({ code, reason: '' });
  }
  texts() {
    return this.sent.filter((m): m is string => typeof m === 'string').map((m) => JSON.parse(m));
  }
}

const skeleton = proto.JOINT_NAMES.map((name, i) => ({ name, parent: proto.JOINT_PARENTS[i], offset: [0, i === 0 ? 0.95 : 0.1, 0] as proto.Vec3 }));
const welcome = (id: number) => JSON.stringify({
  type: 'welcome', version: 1, avatar_id: id, room: 'demo', tick_rate_hz: 60, t: 10,
  avatars: [{ id, name: 'me', profile: { sex: 'female', mass_kg: 60 }, skeleton }, { id: 1, name: 'bot-1', profile: { sex: 'male', mass_kg: 70 }, skeleton }],
});
const rotations = Array.from({ length: 22 }, () => [0, 0, 0, 1] as proto.Quat);
const frame = (tick: number, bodies: { id: number; seq: number }[]) => proto.encodeFrame({
  type: 'frame', tick, t: tick / 60,
  avatars: bodies.map((b) => ({ id: b.id, last_seq: b.seq, root: [0, 0.95, 0] as proto.Vec3, rotations, feet: [0, 0] as [number, number] })),
});
const join = { room: 'demo', name: 'me', profile: { sex: 'female' as const, massKg: 60 } };

describe('EmbodyClient', () => {
  beforeEach(() => {
    FakeSocket.all = [];
    vi.stubGlobal('WebSocket', FakeSocket);
    vi.useFakeTimers();
  });
  afterEach(() => {
    vi.useRealTimers();
    vi.unstubAllGlobals();
  });

  it('joins on open with the embody.v1 subprotocol and the profile', () => {
    const c = new EmbodyClient();
    c.connect('ws://127.0.0.1:1/v1/avatar', { ...join, token: 'a.b.1.sig' });
    const ws = FakeSocket.all[0];
    expect(ws.protocol).toBe('embody.v1');
    expect(ws.url).toBe('ws://127.0.0.1:1/v1/avatar?room=demo&token=a.b.1.sig');
    expect(c.state).toBe('connecting');
    ws.open();
    expect(c.state).toBe('joining');
    const [m] = ws.texts();
    expect(m).toMatchObject({ type: 'join', version: 1, room: 'demo', name: 'me', profile: { sex: 'female', mass_kg: 60 } });
  });

  it('sends no pose before the welcome, then binary poses; frames fill the buffer; last_seq gives latency', () => {
    const c = new EmbodyClient();
    c.connect('ws://x/v1/avatar', join);
    const ws = FakeSocket.all[0];
    ws.open();
    const pose = new ScriptedPoseSource().poseAt(1, 1);
    expect(c.sendPose(pose)).toBe(false);
    ws.receive(welcome(5));
    expect(c.state).toBe('joined');
    expect(c.selfId).toBe(5);
    expect([...c.avatars.keys()].sort()).toEqual([1, 5]);
    expect(c.sendPose(pose)).toBe(true);
    const bin = ws.sent.filter((m) => typeof m !== 'string') as Uint8Array[];
    expect(bin).toHaveLength(1);
    const decoded = proto.decodePoseBinary(bin[0]);
    expect(decoded.ok && decoded.value.seq).toBe(1);
    expect(c.sendPose(pose)).toBe(false); // same instant: above the 110 Hz cap
    ws.receive(frame(600, [{ id: 1, seq: 9 }, { id: 5, seq: 1 }]));
    expect(c.stats.framesTotal).toBe(1);
    expect(c.buffer.size).toBe(1);
    expect(c.lastFrame!.bodies.map((b) => b.id)).toEqual([1, 5]);
    expect(Number.isFinite(c.stats.poseToFrameMs)).toBe(true);
    ws.receive('{"type":"avatar_left","id":1}');
    expect([...c.avatars.keys()]).toEqual([5]);
    ws.receive(new Uint8Array([1, 2, 0]));
    expect(c.stats.decodeErrors).toBe(1);
  });

  it('pings every second and measures the round trip from the pong', () => {
    const c = new EmbodyClient();
    c.connect('ws://x/v1/avatar', join);
    const ws = FakeSocket.all[0];
    ws.open();
    vi.advanceTimersByTime(1000);
    const ping = ws.texts().find((m) => m.type === 'ping');
    expect(ping).toBeDefined();
    ws.receive(JSON.stringify({ type: 'pong', t: ping.t, server_t: 11 }));
    expect(c.stats.rttMs).toBeGreaterThanOrEqual(0);
    expect(c.stats.rttMs).toBeLessThan(1000);
  });

  it('leave sends leave and closes for good', () => {
    const c = new EmbodyClient();
    c.connect('ws://x/v1/avatar', join);
    const ws = FakeSocket.all[0];
    ws.open();
    ws.receive(welcome(2));
    c.leave();
    expect(ws.texts().at(-1)).toEqual({ type: 'leave' });
    expect(c.state).toBe('closed');
    vi.advanceTimersByTime(60000);
    expect(FakeSocket.all).toHaveLength(1);
  });

  it('reconnects with backoff after a retryable close, not after a client error', () => {
    const c = new EmbodyClient();
    c.connect('ws://x/v1/avatar', join);
    FakeSocket.all[0].open();
    FakeSocket.all[0].drop(1001); // server going away
    expect(c.state).toBe('reconnecting');
    vi.advanceTimersByTime(999);
    expect(FakeSocket.all).toHaveLength(1);
    vi.advanceTimersByTime(1);
    expect(FakeSocket.all).toHaveLength(2);
    FakeSocket.all[1].drop(1006); // refused again: wait 2 s
    vi.advanceTimersByTime(1999);
    expect(FakeSocket.all).toHaveLength(2);
    vi.advanceTimersByTime(1);
    expect(FakeSocket.all).toHaveLength(3);
    FakeSocket.all[2].open();
    expect(FakeSocket.all[2].texts()[0]).toMatchObject({ type: 'join', room: 'demo' });
    expect(FakeSocket.all[2].url).toBe('ws://x/v1/avatar?room=demo'); // the gateway routes it to the room's server
    FakeSocket.all[2].drop(4001); // bad token: retrying cannot help
    expect(c.state).toBe('error');
    vi.advanceTimersByTime(60000);
    expect(FakeSocket.all).toHaveLength(3);
  });
});
