// End-to-end test of the viewer against a running embody-server (scripts/e2e starts it).
// Starts nothing itself. Environment: E2E_URL (the server's page, required), E2E_BOTS (demo bots
// the server runs, default 3; at least 1), E2E_PROFILE_DIR (a fresh Chromium profile dir).
//
// Checks, each with a deadline:
//   1. a spectator page joins the demo room, the HUD counts the bots, their bodies stand on the floor;
//   2. the canvas is drawn (not uniform) and its pixels change between two screenshots;
//   2b. every body is drawn as a skinned VRM model (the default mannequin), its mesh's lowest point
//      near the floor, its top at head height and its head bone on the body's head, the bodies change the picture against the same
//      scene without them, and the capsule view toggles back and forth;
//   3. a scripted headset client (?scripted=1) gets its own avatar back (frames carry its id with
//      last_seq advancing), its head is at head height near the scripted HMD, and the spectator
//      sees one more body.
import { chromium } from 'playwright-core';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const url = process.env.E2E_URL;
if (!url) {
  console.error('viewer.e2e: set E2E_URL (scripts/e2e does)');
  process.exit(2);
}
const bots = Number(process.env.E2E_BOTS ?? 3);
const ownProfile = !process.env.E2E_PROFILE_DIR;
const profileDir = process.env.E2E_PROFILE_DIR ?? mkdtempSync(join(tmpdir(), 'embody-chromium-'));
const FLAGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
];

let failures = 0;
const t0 = Date.now();
const log = (...a) => console.log(`[${((Date.now() - t0) / 1000).toFixed(1)}s]`, ...a);
function check(ok, what, detail = '') {
  log(`${ok ? 'ok  ' : 'FAIL'} ${what}${detail ? ` — ${detail}` : ''}`);
  if (!ok) failures++;
  return ok;
}
async function waitFor(page, fn, arg, timeoutMs) {
  try {
    await page.waitForFunction(fn, arg, { timeout: timeoutMs, polling: 100 });
    return true;
  } catch {
    return false;
  }
}
const state = (page) => page.evaluate(() => window.__embody.state());

// Fraction of pixels that differ (any channel by more than 8) between two PNG screenshots, and
// the standard deviation of the first one's luminance, computed in the page.
async function comparePngs(page, a, b) {
  return page.evaluate(async ([a64, b64]) => {
    const load = async (s) => createImageBitmap(await (await fetch(`data:image/png;base64,${s}`)).blob());
    const [ia, ib] = await Promise.all([load(a64), load(b64)]);
    const w = ia.width, h = ia.height;
    const px = (img) => {
      const c = new OffscreenCanvas(w, h);
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      return g.getImageData(0, 0, w, h).data;
    };
    const da = px(ia), db = px(ib);
    let diff = 0, sum = 0, sum2 = 0;
    for (let i = 0; i < da.length; i += 4) {
      if (Math.abs(da[i] - db[i]) > 8 || Math.abs(da[i + 1] - db[i + 1]) > 8 || Math.abs(da[i + 2] - db[i + 2]) > 8) diff++;
      const l = 0.2126 * da[i] + 0.7152 * da[i + 1] + 0.0722 * da[i + 2];
      sum += l;
      sum2 += l * l;
    }
    const n = da.length / 4;
    return { changed: diff / n, lumaStd: Math.sqrt(Math.max(0, sum2 / n - (sum / n) ** 2)), w, h };
  }, [a.toString('base64'), b.toString('base64')]);
}

const context = await chromium.launchPersistentContext(profileDir, {
  executablePath: '/usr/bin/chromium',
  headless: true,
  args: FLAGS,
  viewport: { width: 640, height: 360 },
});
try {
  check(bots >= 1, 'the server runs demo bots (E2E_BOTS >= 1)', `E2E_BOTS=${bots}`);
  // ---- 1. Spectator ----
  const viewer = await context.newPage();
  viewer.on('pageerror', (e) => log('page error (viewer):', e.message));
  viewer.on('console', (m) => m.type() === 'error' && log('console error (viewer):', m.text()));
  await viewer.goto(`${url}?autoconnect=1&room=demo&name=e2e-viewer&spectate=1&labels=0&quality=low`, { waitUntil: 'load' });
  const joined = await waitFor(viewer, () => window.__embody?.state().connection === 'joined', null, 10000);
  check(joined, 'spectator joined the demo room', joined ? '' : JSON.stringify(await state(viewer).catch(() => null)));

  const counted = await waitFor(viewer, (n) => window.__embody.state().bodies >= n, bots, 15000);
  let s = await state(viewer);
  check(counted && s.bodies === bots, `bodies drawn = bots (${bots})`, `bodies ${s.bodies}, users ${s.users}, frames/s ${s.stats.framesPerS}, frames total ${s.stats.framesTotal}`);
  await waitFor(viewer, () => / bodies/.test(window.__embody.state().hud ?? ''), null, 2000);
  s = await state(viewer);
  check(new RegExp(`\\b${bots} bodies\\b`).test(s.hud) && new RegExp(`\\b${bots + 1} in room\\b`).test(s.hud),
    'HUD counts the bots (and the spectator as a user)', JSON.stringify(s.hud.split('\n')[2] ?? ''));
  // The frame-rate meter needs a full measurement window after joining: wait for it (up to 5 s)
  // rather than read it the moment the first bodies appear.
  await waitFor(viewer, () => window.__embody.state().stats.framesPerS >= 20, null, 5000);
  s = await state(viewer);
  check(s.stats.framesPerS >= 20, 'frames arrive at a steady rate', `${s.stats.framesPerS} frames/s`);

  const bodies = await viewer.evaluate(() => window.__embody.bodies());
  // Mocap bots may crouch or sit for a moment, so "standing" means: feet on the floor, both feet
  // below the hips and the head above them; and most bodies are upright (hips above 0.6 m). A bot
  // picking something up from the floor bends its trunk nearly flat (docs/solver.md, "Deep bends
  // hinge": the head can come down to 0.3 m above the hips), so the head need only be 5 cm above
  // the hips (on every bundled clip it stays at least 0.15 m above them: tools/eval/
  // dump_report.py's "head above the pelvis at least").
  const y = (b, j) => b.joints[j][1];
  const grounded = bodies.filter((b) => {
    const footY = Math.min(y(b, 16), y(b, 20), y(b, 17), y(b, 21));
    return footY > -0.1 && footY < 0.25 && y(b, 16) < y(b, 0) - 0.1 && y(b, 20) < y(b, 0) - 0.1 && y(b, 5) > y(b, 0) + 0.05;
  });
  const upright = bodies.filter((b) => y(b, 0) > 0.6 && y(b, 16) < y(b, 0) - 0.5 && y(b, 20) < y(b, 0) - 0.5);
  const describe = bodies.map((b) => `${b.name}: hips ${y(b, 0).toFixed(2)} head ${y(b, 5).toFixed(2)} feet ${y(b, 16).toFixed(2)}/${y(b, 20).toFixed(2)}`).join('; ');
  check(bodies.length > 0 && grounded.length === bodies.length, 'every body has its feet on the floor, under its hips, head above', describe);
  check(upright.length * 2 > bodies.length, 'most bodies stand upright, legs under them', `${upright.length} of ${bodies.length} upright`);

  // ---- 2. Pixels ----
  // Hide the HUD and the panel (their text changes on its own) so only the 3D view is compared.
  await viewer.addStyleTag({ content: '#hud, #panel { visibility: hidden !important; }' });
  const canvas = viewer.locator('canvas#view');
  const shotA = await canvas.screenshot();
  await viewer.waitForTimeout(700);
  const shotB = await canvas.screenshot();
  const cmp = await comparePngs(viewer, shotA, shotB);
  check(cmp.lumaStd > 1.5, 'the canvas shows a scene (not a uniform colour)', `luma std ${cmp.lumaStd.toFixed(1)}`);
  check(cmp.changed > 0.001, 'canvas pixels change between two screenshots 0.7 s apart', `${(cmp.changed * 100).toFixed(2)} % of ${cmp.w}×${cmp.h} pixels changed`);

  // ---- 2b. Skinned VRM bodies ----
  const skinned = await waitFor(viewer, (n) => window.__embody.state().skinnedBodies >= n, bots, 15000);
  s = await state(viewer);
  check(skinned && s.skinnedBodies === s.bodies, 'every body is a skinned VRM model', `${s.skinnedBodies} skinned of ${s.bodies} bodies`);
  const skins = await viewer.evaluate(() => window.__embody.bodies());
  // The mannequin's soles are its lowest point: near the floor whenever a foot is planted (a bot
  // may be mid-step with the other foot up; the lower one is down). Its top is the head.
  const skinDesc = skins.map((b) => b.skinBounds ? `${b.name}: mesh y ${b.skinBounds[0][1].toFixed(2)}..${b.skinBounds[1][1].toFixed(2)}` : `${b.name}: none`).join('; ');
  const onFloor = skins.filter((b) => b.skinBounds && b.skinBounds[0][1] > -0.08 && b.skinBounds[0][1] < 0.12);
  check(skins.length > 0 && onFloor.length === skins.length, 'every skinned body has its feet on the floor (mesh bottom within -0.08..0.12 m)', skinDesc);
  // Its top is the head (20–30 cm above the head joint) or a raised hand (up to an arm's length).
  const tall = skins.filter((b) => b.skinBounds && b.skinBounds[1][1] > b.joints[5][1] + 0.1 && b.skinBounds[1][1] < b.joints[5][1] + 0.9);
  check(tall.length === skins.length, 'every skinned body covers its head (mesh top 0.1–0.9 m above the head joint)', skinDesc);
  // The model's head bone sits on the body's head joint: the HMD is where the model's eyes are.
  const headGap = (b) => b.skinHead ? Math.hypot(...b.skinHead.map((v, k) => v - b.joints[5][k])) : Infinity;
  const headDesc = skins.map((b) => `${b.name}: ${(headGap(b) * 100).toFixed(1)} cm`).join('; ');
  check(skins.every((b) => headGap(b) < 0.05), "every skinned model's head bone is on its body's head joint (within 5 cm)", headDesc);
  const withBodies = await canvas.screenshot();
  await viewer.evaluate(() => window.__embody.setBodiesHidden(true));
  await viewer.waitForTimeout(300);
  const empty = await canvas.screenshot();
  await viewer.evaluate(() => window.__embody.setBodiesHidden(false));
  const vsEmpty = await comparePngs(viewer, withBodies, empty);
  check(vsEmpty.changed > 0.003, 'the skinned bodies change the picture against the empty scene', `${(vsEmpty.changed * 100).toFixed(2)} % of pixels differ`);
  await viewer.evaluate(() => window.__embody.setCapsules(true));
  await viewer.waitForTimeout(200);
  const caps = await state(viewer);
  await viewer.evaluate(() => window.__embody.setCapsules(false));
  await viewer.waitForTimeout(200);
  const back = await state(viewer);
  check(caps.skinnedBodies === 0 && caps.bodies === bots && back.skinnedBodies === bots, 'the capsule view toggles the skinned models off and on', `capsules: ${caps.skinnedBodies} skinned of ${caps.bodies}; back: ${back.skinnedBodies}`);

  // ---- 3. Scripted headset ----
  const headset = await context.newPage();
  headset.on('pageerror', (e) => log('page error (headset):', e.message));
  await headset.goto(`${url}?autoconnect=1&room=demo&name=e2e-headset&scripted=1&cx=0&cz=4&labels=0&quality=low`, { waitUntil: 'load' });
  const own = await waitFor(headset, () => {
    const st = window.__embody.state();
    return st.connection === 'joined' && st.ownBodyVisible && st.ownBodyFrames > 30 && st.lastAckSeq > 10;
  }, null, 15000);
  const hs = await state(headset);
  check(own, 'scripted headset gets its own avatar back', `self #${hs.selfId}, own-body frames ${hs.ownBodyFrames}, poses sent ${hs.posesSent}, last_seq echoed ${hs.lastAckSeq}, state ${hs.connection} ${hs.detail}`);
  const seqA = hs.lastAckSeq;
  await headset.waitForTimeout(500);
  const hs2 = await state(headset);
  check(hs2.lastAckSeq > seqA, 'its last_seq keeps advancing', `${seqA} → ${hs2.lastAckSeq}`);
  check(hs2.calibrationsSent >= 1, 'it sent its model\'s proportions in a calibrate', `${hs2.calibrationsSent} calibrate(s) sent`);
  const mine = (await headset.evaluate(() => window.__embody.bodies())).find((b) => b.name === 'e2e-headset');
  if (check(!!mine, 'its body is drawn on its own page')) {
    const head = mine.joints[5], hips = mine.joints[0];
    const r = Math.hypot(hips[0] - 0, hips[2] - 4);
    check(head[1] > 1.3 && head[1] < 1.8, 'own head at head height (local tracking)', `head y ${head[1].toFixed(2)}`);
    check(r > 0.5 && r < 1.9, 'own hips near the scripted circle (r = 1.2 m around (0, 4))', `hips at distance ${r.toFixed(2)} m`);
    check(Math.min(mine.joints[16][1], mine.joints[20][1]) < 0.25, 'own feet near the floor', `feet y ${mine.joints[16][1].toFixed(2)}/${mine.joints[20][1].toFixed(2)}`);
  }
  const seen = await waitFor(viewer, (n) => window.__embody.state().bodies >= n, bots + 1, 5000);
  s = await state(viewer);
  check(seen && s.userNames.includes('e2e-headset'), 'the spectator sees the headset user too', `bodies ${s.bodies}, users ${s.userNames.join(',')}`);

} catch (e) {
  check(false, 'no exception', e?.stack ?? String(e));
} finally {
  await context.close();
  if (ownProfile) rmSync(profileDir, { recursive: true, force: true });
}
log(failures === 0 ? 'viewer e2e: all checks passed' : `viewer e2e: ${failures} check(s) failed`);
process.exit(failures === 0 ? 0 : 1);
