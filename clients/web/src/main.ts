// The viewer page: join form and profile menu, HUD, view options, the render loop, WebXR, and the
// test hooks on window.__embody (docs/web-client.md).
import { Color, Vector3 } from 'three';
import { EmbodyClient, defaultServerUrl, type ConnectionState } from './net/client';
import { World } from './scene/world';
import { AvatarView } from './scene/avatar_view';
import { ScriptedPoseSource, WebXRPoseSource, type PoseSource } from './pose/source';
import type { AvatarMeta, BodyState, Profile, Sex, TrackedPose } from './body/types';
import { J } from './body/joints';
import { MAX_AVATAR_BYTES } from './proto/wire';
import type { Proportions } from './proto';
import {
  DEFAULT_AVATAR, MAX_VRM_BYTES, avatarUrl, disposeVrm, fetchVrmBytes, parseVrm, tintMannequin,
} from './scene/vrm_loader';

const params = new URLSearchParams(location.search);
const flag = (k: string) => params.has(k) && params.get(k) !== '0' && params.get(k) !== 'false';
const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

const ui = {
  form: $<HTMLFormElement>('join-form'),
  name: $<HTMLInputElement>('name'),
  room: $<HTMLInputElement>('room'),
  sex: $<HTMLSelectElement>('sex'),
  mass: $<HTMLInputElement>('mass'),
  height: $<HTMLInputElement>('height'),
  spectate: $<HTMLInputElement>('spectate'),
  connect: $<HTMLButtonElement>('connect'),
  leave: $<HTMLButtonElement>('leave'),
  enterVr: $<HTMLButtonElement>('enter-vr'),
  calibrate: $<HTMLButtonElement>('calibrate'),
  xrNote: $<HTMLParagraphElement>('xr-note'),
  mirror: $<HTMLInputElement>('opt-mirror'),
  labels: $<HTMLInputElement>('opt-labels'),
  debug: $<HTMLInputElement>('opt-debug'),
  capsules: $<HTMLInputElement>('opt-capsules'),
  vrmFile: $<HTMLInputElement>('vrm-file'),
  avatarNote: $<HTMLParagraphElement>('avatar-note'),
  legend: $<HTMLDivElement>('legend'),
  hud: $<HTMLPreElement>('hud'),
};

ui.name.value = params.get('name') ?? `guest-${Math.floor(Math.random() * 9000 + 1000)}`;
ui.room.value = params.get('room') ?? 'demo';
if (params.get('sex') === 'male' || params.get('sex') === 'female') ui.sex.value = params.get('sex')!;
if (params.has('mass')) ui.mass.value = params.get('mass')!;
if (params.has('height')) ui.height.value = params.get('height')!;
const scripted = flag('scripted');
ui.spectate.checked = flag('spectate') || (!scripted && !params.has('spectate'));
ui.mirror.checked = flag('mirror');
ui.debug.checked = flag('debug');
ui.capsules.checked = flag('capsules');
if (params.has('labels')) ui.labels.checked = flag('labels');
if (params.get('panel') === '0') $<HTMLDetailsElement>('panel').open = false;

const world = new World($<HTMLCanvasElement>('view'), params.get('quality') === 'low' ? 'low' : 'high');
const views = new Map<number, AvatarView>();
let framedOnce = false;
let poseSource: PoseSource | null = null;
let xrSource: WebXRPoseSource | null = null;
let renderFps = 0;
let renderCount = 0;
let posesSent = 0;
let ownBodyFrames = 0;
const serverUrl = params.get('server') ?? defaultServerUrl(location);

const client = new EmbodyClient({
  state: (s) => onState(s),
  welcome: () => {
    clearViews(); // ids are the server's: after a reconnect they may belong to someone else
    if (!ui.spectate.checked || xrSource) startPoseSource();
  },
  avatarsChanged: () => syncViews(),
  frame: (f) => {
    if (client.selfId && f.bodies.some((b) => b.id === client.selfId)) ownBodyFrames++;
  },
});

function profile(): Profile {
  const h = parseFloat(ui.height.value);
  const p: Profile = { sex: ui.sex.value as Sex, massKg: parseFloat(ui.mass.value) || 70 };
  if (Number.isFinite(h)) p.heightM = h;
  return p;
}

function connect(): void {
  client.connect(serverUrl, {
    room: ui.room.value.trim(), name: ui.name.value.trim() || 'guest', profile: profile(),
    token: params.get('token') ?? undefined, avatar: sharedAvatar(),
  });
}

function onState(s: ConnectionState): void {
  const live = s === 'connecting' || s === 'joining' || s === 'joined' || s === 'reconnecting';
  ui.connect.disabled = live;
  ui.leave.disabled = !live;
  for (const el of [ui.name, ui.room, ui.spectate]) el.disabled = live;
  ui.calibrate.disabled = s !== 'joined' || (ui.spectate.checked && !xrSource);
  if (!live || s === 'reconnecting') stopPoseSource();
  if (!live) clearViews();
}

function startPoseSource(): void {
  stopPoseSource();
  const onPose = (p: TrackedPose) => {
    if (client.sendPose(p)) posesSent++;
  };
  if (xrSource) {
    poseSource = xrSource;
  } else if (scripted) {
    const cx = parseFloat(params.get('cx') ?? '0'), cz = parseFloat(params.get('cz') ?? '0');
    poseSource = new ScriptedPoseSource({ center: [cx, cz], radiusM: parseFloat(params.get('radius') ?? '1.2') });
  } else {
    return; // no headset and not scripted: nothing to send
  }
  poseSource.start(onPose);
}

function stopPoseSource(): void {
  if (poseSource && poseSource !== xrSource) poseSource.stop();
  poseSource = null;
}

// ---- Avatar models ----
// Each body is drawn with a VRM model: the own body with the file the user opened (it stays on
// this machine: others see the default) or the model at ?vrm=URL, every other body with the
// model its join named (a URL or the bundled mannequin), falling back to the mannequin.
interface ModelChoice {
  key: string;
  bytes: () => Promise<ArrayBuffer>;
  mannequin: boolean;
}
const defaultModel: ModelChoice = {
  key: avatarUrl(DEFAULT_AVATAR, location.href)!,
  bytes: () => fetchVrmBytes(avatarUrl(DEFAULT_AVATAR, location.href)!),
  mannequin: true,
};
function urlModel(avatar: string | undefined): ModelChoice {
  const url = avatarUrl(avatar, location.href);
  if (!url || url === defaultModel.key) return defaultModel;
  return { key: url, bytes: () => fetchVrmBytes(url), mannequin: false };
}
let ownModel: ModelChoice = urlModel(params.get('vrm') ?? undefined);
/** What the join tells the others to draw: the ?vrm= URL (a file opened here is never sent). */
function sharedAvatar(): string | undefined {
  const v = params.get('vrm');
  return v && !ownModel.key.startsWith('file:') && ownModel !== defaultModel && new TextEncoder().encode(ownModel.key).length <= MAX_AVATAR_BYTES ? ownModel.key : undefined;
}
const skinKeys = new Map<number, string>(); // the model each view was given or is loading
let ownProportions: Proportions | null = null; // of the own body's model, once loaded
let calibrationsSent = 0;

function modelFor(meta: AvatarMeta): ModelChoice {
  return meta.id === client.selfId ? ownModel : urlModel(meta.avatar);
}

function skinView(view: AvatarView, choice: ModelChoice = modelFor(view.meta)): void {
  const id = view.meta.id;
  if (skinKeys.get(id) === choice.key) return;
  skinKeys.set(id, choice.key);
  choice.bytes().then(parseVrm).then((vrm) => {
    if (views.get(id) !== view || skinKeys.get(id) !== choice.key) {
      disposeVrm(vrm); // the view left or chose another model meanwhile
      return;
    }
    if (choice.mannequin) tintMannequin(vrm, colorFor(id, id === client.selfId));
    view.setSkin(vrm);
    if (id === client.selfId) {
      ui.avatarNote.textContent = choice.mannequin ? '' : 'Your avatar is loaded.';
      ownProportions = view.modelProportions();
      // The solver fits the body to the model the user wears (its proportions, protocol.md §3);
      // a spectator has no body to fit.
      if (ownProportions && client.joined && (!ui.spectate.checked || xrSource)) {
        client.calibrate({}, ownProportions);
        calibrationsSent++;
      }
    }
  }).catch((e: unknown) => {
    console.warn(`avatar model for #${id} (${choice.key}):`, e);
    if (id === client.selfId) ui.avatarNote.textContent = `Could not load the avatar: ${e instanceof Error ? e.message : String(e)}`;
    if (views.get(id) === view && skinKeys.get(id) === choice.key && choice !== defaultModel) skinView(view, defaultModel);
  });
}

ui.vrmFile.addEventListener('change', () => {
  const file = ui.vrmFile.files?.[0];
  if (!file) return;
  if (file.size > MAX_VRM_BYTES) {
    ui.avatarNote.textContent = `${file.name} is larger than ${MAX_VRM_BYTES >> 20} MiB.`;
    return;
  }
  ownModel = { key: `file:${file.name}:${file.size}:${file.lastModified}`, bytes: () => file.arrayBuffer(), mannequin: false };
  ui.avatarNote.textContent = `Loading ${file.name}…`;
  const own = views.get(client.selfId);
  if (own) skinView(own);
});

function colorFor(id: number, self: boolean): Color {
  if (self) return new Color().setHSL(0.12, 0.85, 0.55);
  return new Color().setHSL(((id * 0.618034) % 1 + 0.5) % 1, 0.45, 0.52);
}

function syncViews(): void {
  for (const [id, view] of views) {
    if (!client.avatars.has(id)) {
      world.scene.remove(view.group);
      view.dispose();
      views.delete(id);
      skinKeys.delete(id);
    }
  }
  for (const [id, meta] of client.avatars) {
    const existing = views.get(id);
    if (existing) {
      existing.setMeta(meta);
      skinView(existing);
    } else addView(meta);
  }
}

function addView(meta: AvatarMeta): AvatarView {
  const view = new AvatarView(meta, colorFor(meta.id, meta.id === client.selfId), meta.id === client.selfId);
  view.group.visible = false; // until its first body arrives
  view.setLabel(ui.labels.checked);
  view.setDebug(ui.debug.checked);
  view.setCapsules(ui.capsules.checked);
  views.set(meta.id, view);
  world.scene.add(view.group);
  skinView(view);
  return view;
}

function clearViews(): void {
  for (const view of views.values()) {
    world.scene.remove(view.group);
    view.dispose();
  }
  views.clear();
  skinKeys.clear();
}

let bodiesHidden = false;
let visibleBodies = 0;
const skinnedBodies = () => [...views.values()].filter((v) => v.group.visible && v.skinned).length;
function updateBodies(nowS: number): void {
  const sample = client.buffer.sample(nowS);
  visibleBodies = 0;
  if (!sample) {
    for (const v of views.values()) v.group.visible = false;
    return;
  }
  const local = poseSource?.latest() ?? null;
  for (const [id, view] of views) {
    const body: BodyState | undefined = sample.bodies.get(id);
    if (!body) {
      view.group.visible = false;
      continue;
    }
    view.group.visible = !bodiesHidden;
    if (bodiesHidden) continue;
    visibleBodies++;
    const self = id === client.selfId;
    view.update(body, self && local ? { head: local.hmd, left: local.left, right: local.right, hideHead: world.renderer.xr.isPresenting } : {});
  }
  if (!framedOnce && visibleBodies > 0 && !world.renderer.xr.isPresenting) {
    framedOnce = true;
    const c = new Vector3();
    let n = 0;
    for (const v of views.values()) if (v.group.visible) { c.add(v.world.positions[J.hips]); n++; }
    c.divideScalar(n);
    let r = 0;
    for (const v of views.values()) if (v.group.visible) r = Math.max(r, Math.hypot(v.world.positions[J.hips].x - c.x, v.world.positions[J.hips].z - c.z));
    world.frame(c, r);
  }
}

// ---- Render loop ----
world.renderer.setAnimationLoop((_t, frame) => {
  if (frame && xrSource) {
    const space = world.renderer.xr.getReferenceSpace();
    if (space) xrSource.onXRFrame(frame, space);
  }
  updateBodies(performance.now() / 1000);
  if (!world.renderer.xr.isPresenting) world.controls.update();
  world.renderer.render(world.scene, world.camera);
  renderCount++;
});
setInterval(() => {
  renderFps = renderCount;
  renderCount = 0;
}, 1000);

// ---- HUD ----
function fmtBytes(b: number): string {
  return b >= 1e6 ? `${(b / 1e6).toFixed(2)} MB/s` : `${(b / 1e3).toFixed(1)} kB/s`;
}
function fmtMs(x: number): string {
  return Number.isFinite(x) ? `${x.toFixed(1)} ms` : '–';
}
function hudText(): string {
  const s = client.stats;
  const me = client.avatars.get(client.selfId);
  const mode = poseSource ? poseSource.kind : 'spectator';
  return [
    `state    ${client.state}${client.detail ? ` (${client.detail})` : ''}`,
    `you      ${me ? `#${me.id} ${me.name}` : '–'} · ${mode}`,
    `users    ${client.avatars.size} in room · ${visibleBodies} bodies · ${skinnedBodies()} skinned`,
    `render   ${renderFps} fps`,
    `frames   ${s.framesPerS} /s (tick ${client.tickHz} Hz)`,
    `buffer   ${client.buffer.delayTicks} ticks = ${fmtMs(client.buffer.delayS * 1000)} · ${client.buffer.size} frames`,
    `latency  rtt ${fmtMs(s.rttMs)} · pose→body ${fmtMs(s.poseToFrameMs)}`,
    `down     ${fmtBytes(s.bytesDownPerS)} · up ${fmtBytes(s.bytesUpPerS)}`,
  ].join('\n');
}
setInterval(() => (ui.hud.textContent = hudText()), 250);
ui.hud.textContent = hudText();

// ---- UI events ----
ui.form.addEventListener('submit', (e) => {
  e.preventDefault();
  connect();
});
ui.leave.addEventListener('click', () => client.leave());
ui.calibrate.addEventListener('click', () => {
  const p = profile();
  client.calibrate(p.heightM === undefined ? { sex: p.sex, massKg: p.massKg } : p, ownProportions ?? undefined);
  calibrationsSent++;
});
ui.mirror.addEventListener('change', () => world.setMirror(ui.mirror.checked));
ui.labels.addEventListener('change', () => views.forEach((v) => v.setLabel(ui.labels.checked)));
ui.capsules.addEventListener('change', () => views.forEach((v) => v.setCapsules(ui.capsules.checked)));
ui.debug.addEventListener('change', () => {
  views.forEach((v) => v.setDebug(ui.debug.checked));
  ui.legend.hidden = !ui.debug.checked;
});
world.setMirror(ui.mirror.checked);
ui.legend.hidden = !ui.debug.checked;

// ---- WebXR ----
async function setupXr(): Promise<void> {
  const xr = (navigator as Navigator & { xr?: XRSystem }).xr;
  let supported = false;
  if (xr) {
    try {
      supported = await xr.isSessionSupported('immersive-vr');
    } catch {
      supported = false;
    }
  }
  if (!supported) {
    ui.enterVr.disabled = true;
    ui.xrNote.textContent = !window.isSecureContext
      ? 'VR unavailable: WebXR needs a secure context (https, or localhost).'
      : 'VR unavailable: this browser has no immersive WebXR device. Open the page in a headset browser.';
    return;
  }
  ui.enterVr.disabled = false;
  ui.xrNote.textContent = 'Headset found: Enter VR streams your HMD and controllers.';
  ui.enterVr.addEventListener('click', async () => {
    if (world.renderer.xr.isPresenting) {
      await world.renderer.xr.getSession()?.end();
      return;
    }
    const session = await xr!.requestSession('immersive-vr', { requiredFeatures: ['local-floor'] });
    xrSource = new WebXRPoseSource();
    session.addEventListener('end', () => {
      xrSource = null;
      stopPoseSource();
      ui.enterVr.textContent = 'Enter VR';
      world.resize();
      if (client.joined && scripted) startPoseSource();
    });
    await world.renderer.xr.setSession(session);
    ui.enterVr.textContent = 'Exit VR';
    ui.spectate.checked = false;
    ui.calibrate.disabled = !client.joined;
    if (client.joined) startPoseSource();
    else connect();
  });
}
void setupXr();

// ---- Test hooks ----
declare global {
  interface Window {
    __embody: unknown;
  }
}
window.__embody = {
  state: () => ({
    connection: client.state,
    detail: client.detail,
    selfId: client.selfId,
    room: client.room,
    tickHz: client.tickHz,
    users: client.avatars.size,
    userNames: [...client.avatars.values()].map((a) => a.name),
    bodies: visibleBodies,
    skinnedBodies: skinnedBodies(),
    bodyIds: client.lastFrame ? client.lastFrame.bodies.map((b) => b.id) : [],
    ownBodyVisible: views.get(client.selfId)?.group.visible ?? false,
    ownBodyFrames,
    lastAckSeq: client.lastFrame?.bodies.find((b) => b.id === client.selfId)?.lastSeq ?? 0,
    posesSent,
    calibrationsSent,
    poseSource: poseSource?.kind ?? null,
    renderFps,
    stats: { ...client.stats },
    hud: ui.hud.textContent,
  }),
  connect,
  leave: () => client.leave(),
  setDebug: (on: boolean) => {
    ui.debug.checked = on;
    ui.debug.dispatchEvent(new Event('change'));
  },
  setCapsules: (on: boolean) => {
    ui.capsules.checked = on;
    ui.capsules.dispatchEvent(new Event('change'));
  },
  /** Hides (or shows again) every body, for comparing the scene with and without them. */
  setBodiesHidden: (hidden: boolean) => {
    bodiesHidden = hidden;
  },
  setMirror: (on: boolean) => {
    ui.mirror.checked = on;
    world.setMirror(on);
  },
  frameCamera: (x: number, y: number, z: number, tx: number, ty: number, tz: number) => {
    world.camera.position.set(x, y, z);
    world.controls.target.set(tx, ty, tz);
    world.controls.update();
  },
  bodies: () => [...views.values()].filter((v) => v.group.visible).map((v) => ({
    id: v.meta.id,
    name: v.meta.name,
    joints: v.world.positions.map((p) => [p.x, p.y, p.z]),
    feet: v.lastBody?.feet,
    com: v.com,
    cop: v.cop,
    skinned: v.skinned,
    // The skinned model's world-space bounds as posed now: [min xyz, max xyz].
    skinBounds: (() => {
      const b = v.skinned ? v.skinBounds() : null;
      return b ? [b.min.toArray(), b.max.toArray()] : null;
    })(),
    // The skinned model's head bone in world space (the wire's head joint is where it should be).
    skinHead: v.skinned ? v.skinHead()?.toArray() ?? null : null,
  })),
};

if (flag('autoconnect')) connect();
