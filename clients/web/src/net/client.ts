// The WebSocket session: connect to /v1/avatar (subprotocol embody.v1), join, receive the welcome,
// control messages and binary frames, send poses and pings; keeps the statistics the HUD shows.
import { JitterBuffer } from '../body/interp';
import type { AvatarMeta, BodyFrame, BodyState, Profile, TrackedPose } from '../body/types';
import * as wire from './wire';
import type { Proportions } from '../proto';

export type ConnectionState = 'idle' | 'connecting' | 'joining' | 'joined' | 'reconnecting' | 'closed' | 'error';

export interface JoinParams {
  room: string;
  name: string;
  profile: Profile;
  token?: string;
  /** The avatar model others should draw for this user (a URL or a model's name), display only. */
  avatar?: string;
}

export interface ClientStats {
  /** Binary frames received per second (last full second). */
  framesPerS: number;
  /** Bytes received per second, all messages (last full second). */
  bytesDownPerS: number;
  /** Bytes sent per second. */
  bytesUpPerS: number;
  posesPerS: number;
  /** Ping → pong round trip, ms (NaN before the first pong). */
  rttMs: number;
  /** Own pose sent → first frame carrying it (last_seq) received, ms, smoothed. */
  poseToFrameMs: number;
  framesTotal: number;
  bytesDownTotal: number;
  decodeErrors: number;
}

export interface ClientEvents {
  state?: (state: ConnectionState, detail: string) => void;
  welcome?: () => void;
  avatarsChanged?: () => void;
  frame?: (frame: BodyFrame) => void;
  error?: (code: string, message: string) => void;
}

const now = () => performance.now() / 1000;

export function defaultServerUrl(loc: Location): string {
  const proto = loc.protocol === 'https:' ? 'wss:' : 'ws:';
  return `${proto}//${loc.host}${wire.ENDPOINT_PATH}`;
}

/**
 * The upgrade URL for `join`: the endpoint with `?room=` (so a room-affine gateway routes the
 * socket before the first message; docs/protocol.md §1) and, when there is one, `&token=`.
 */
export function avatarUrl(url: string, join: JoinParams): string {
  const sep = url.includes('?') ? '&' : '?';
  const room = `${wire.ROOM_QUERY_KEY}=${encodeURIComponent(join.room)}`;
  return `${url}${sep}${room}${join.token ? `&token=${encodeURIComponent(join.token)}` : ''}`;
}

export class EmbodyClient {
  state: ConnectionState = 'idle';
  detail = '';
  selfId = 0;
  room = '';
  tickHz = 60;
  readonly avatars = new Map<number, AvatarMeta>();
  readonly buffer = new JitterBuffer({ delayTicks: 2 });
  readonly stats: ClientStats = {
    framesPerS: 0, bytesDownPerS: 0, bytesUpPerS: 0, posesPerS: 0, rttMs: NaN, poseToFrameMs: NaN,
    framesTotal: 0, bytesDownTotal: 0, decodeErrors: 0,
  };
  lastFrame: BodyFrame | null = null;
  private ws: WebSocket | null = null;
  private seq = 0;
  private sentAt = new Map<number, number>();
  private lastAckSeq = 0;
  private pingTimer: ReturnType<typeof setInterval> | null = null;
  private statTimer: ReturnType<typeof setInterval> | null = null;
  private win = { frames: 0, bytesDown: 0, bytesUp: 0, poses: 0 };
  private lastPoseSentS = -Infinity;
  /** Poses are capped below the server's sustained limit (120 Hz). */
  maxPoseRateHz = 110;

  constructor(private readonly events: ClientEvents = {}) {}

  private setState(s: ConnectionState, detail = ''): void {
    this.state = s;
    this.detail = detail;
    this.events.state?.(s, detail);
  }

  /** Reconnect after a retryable close (docs/protocol.md §8), backing off 1, 2, 4 … 15 s. */
  autoReconnect = true;
  private target: { url: string; join: JoinParams } | null = null;
  private attempts = 0;
  private retryTimer: ReturnType<typeof setTimeout> | null = null;

  connect(url: string, join: JoinParams): void {
    this.target = { url, join };
    this.attempts = 0;
    this.open(url, join);
  }

  private open(url: string, join: JoinParams): void {
    this.close();
    this.avatars.clear();
    this.buffer.clear();
    this.selfId = 0;
    this.seq = 0;
    this.sentAt.clear();
    this.lastAckSeq = 0;
    this.lastFrame = null;
    this.setState('connecting', url);
    let ws: WebSocket;
    try {
      ws = new WebSocket(avatarUrl(url, join), wire.SUBPROTOCOL);
    } catch (e) {
      this.setState('error', String(e));
      return;
    }
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    ws.onopen = () => {
      if (this.ws !== ws) return;
      this.setState('joining');
      this.sendText(wire.encodeJoin(join));
      this.pingTimer = setInterval(() => this.sendText(wire.encodePing(now())), 1000);
    };
    ws.onmessage = (ev) => {
      if (this.ws !== ws) return;
      // The event's timeStamp is when the message arrived, not when a busy page got to it.
      const arrival = ev.timeStamp > 0 && ev.timeStamp <= performance.now() ? ev.timeStamp / 1000 : now();
      if (typeof ev.data === 'string') this.onText(ev.data, arrival);
      else this.onBinary(new Uint8Array(ev.data as ArrayBuffer), arrival);
    };
    ws.onerror = () => {
      if (this.ws === ws) this.detail = 'socket error';
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.stopTimers();
      this.ws = null;
      const why = `closed ${ev.code}${ev.reason ? ` ${ev.reason}` : ''}`;
      const normal = ev.code === 1000 || ev.code === 4900;
      if (!normal && this.autoReconnect && this.target && wire.closeIsRetryable(ev.code)) {
        const delayS = Math.min(15, 2 ** this.attempts++);
        this.setState('reconnecting', `${why}; retry in ${delayS} s`);
        const { url: u, join: j } = this.target;
        this.retryTimer = setTimeout(() => {
          this.retryTimer = null;
          if (this.state === 'reconnecting') this.open(u, j);
        }, delayS * 1000);
        return;
      }
      this.setState(normal ? 'closed' : 'error', why);
    };
    this.statTimer = setInterval(() => {
      this.stats.framesPerS = this.win.frames;
      this.stats.bytesDownPerS = this.win.bytesDown;
      this.stats.bytesUpPerS = this.win.bytesUp;
      this.stats.posesPerS = this.win.poses;
      this.win = { frames: 0, bytesDown: 0, bytesUp: 0, poses: 0 };
    }, 1000);
  }

  /** Sends leave and closes. */
  leave(): void {
    this.target = null;
    if (this.ws && this.ws.readyState === WebSocket.OPEN) {
      this.sendText(wire.encodeLeave());
      this.ws.close(1000, 'leave');
    }
    this.close();
    this.setState('closed', 'left');
  }

  private close(): void {
    this.stopTimers();
    if (this.retryTimer !== null) clearTimeout(this.retryTimer);
    this.retryTimer = null;
    if (this.ws) {
      const ws = this.ws;
      this.ws = null;
      try {
        ws.close(1000);
      } catch {
        /* already closed */
      }
    }
  }

  private stopTimers(): void {
    if (this.pingTimer !== null) clearInterval(this.pingTimer);
    if (this.statTimer !== null) clearInterval(this.statTimer);
    this.pingTimer = this.statTimer = null;
  }

  get joined(): boolean {
    return this.state === 'joined';
  }

  /** Sends one binary pose (dropped before the welcome, or above maxPoseRateHz). */
  sendPose(pose: TrackedPose): boolean {
    if (!this.ws || this.state !== 'joined' || this.ws.readyState !== WebSocket.OPEN) return false;
    const t = now();
    if (t - this.lastPoseSentS < 1 / this.maxPoseRateHz) return false;
    this.lastPoseSentS = t;
    const seq = ++this.seq;
    const bytes = wire.encodePose(seq, pose);
    if (!bytes) return false;
    this.sentAt.set(seq, t);
    if (this.sentAt.size > 512) this.sentAt.delete(this.sentAt.keys().next().value as number);
    this.ws.send(bytes);
    this.win.bytesUp += bytes.byteLength;
    this.win.poses++;
    return true;
  }

  /** Re-measures the user; `proportions`: those of the model the user wears (kept by the server). */
  calibrate(profile: Partial<Profile>, proportions?: Proportions): void {
    this.sendText(wire.encodeCalibrate(profile, proportions));
  }

  private sendText(text: string): void {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return;
    this.ws.send(text);
    this.win.bytesUp += text.length;
  }

  private onText(text: string, arrival: number): void {
    this.win.bytesDown += text.length;
    this.stats.bytesDownTotal += text.length;
    const msg = wire.decodeServerText(text);
    if (!msg) {
      this.stats.decodeErrors++;
      return;
    }
    switch (msg.type) {
      case 'welcome':
        this.selfId = msg.avatarId;
        this.room = msg.room;
        this.tickHz = msg.tickRateHz;
        this.buffer.setTickRate(msg.tickRateHz);
        this.avatars.clear();
        for (const a of msg.avatars) this.avatars.set(a.id, a);
        this.attempts = 0;
        this.setState('joined', `room ${msg.room}`);
        this.events.welcome?.();
        this.events.avatarsChanged?.();
        break;
      case 'avatar_joined':
      case 'avatar_updated':
        this.avatars.set(msg.avatar.id, msg.avatar);
        this.events.avatarsChanged?.();
        break;
      case 'avatar_left':
        this.avatars.delete(msg.id);
        this.events.avatarsChanged?.();
        break;
      case 'pong': {
        const rtt = (arrival - msg.clientTimeS) * 1000;
        this.stats.rttMs = Number.isNaN(this.stats.rttMs) ? rtt : this.stats.rttMs * 0.7 + rtt * 0.3;
        break;
      }
      case 'error':
        this.detail = `${msg.code}: ${msg.message}`;
        this.events.error?.(msg.code, msg.message);
        break;
    }
  }

  private onBinary(bytes: Uint8Array, t: number): void {
    this.win.bytesDown += bytes.byteLength;
    this.stats.bytesDownTotal += bytes.byteLength;
    const frame = wire.decodeFrame(bytes);
    if (!frame) {
      this.stats.decodeErrors++;
      return;
    }
    this.win.frames++;
    this.stats.framesTotal++;
    this.lastFrame = frame;
    this.buffer.push(frame, t);
    const self = frame.bodies.find((b: BodyState) => b.id === this.selfId);
    if (self && self.lastSeq > this.lastAckSeq) {
      this.lastAckSeq = self.lastSeq;
      const sent = this.sentAt.get(self.lastSeq);
      if (sent !== undefined) {
        const ms = (t - sent) * 1000;
        this.stats.poseToFrameMs = Number.isNaN(this.stats.poseToFrameMs) ? ms : this.stats.poseToFrameMs * 0.8 + ms * 0.2;
      }
    }
    this.events.frame?.(frame);
  }
}
