// Takes the README screenshot (docs/img/viewer.png) of a running server's viewer page.
// Usage: node test/e2e/screenshot.mjs URL OUT.png [extra query | ?whole query]   (starts nothing)
// e.g. with `embody-server --demo 6 --web-root clients/web/dist` on 8080:
//   node test/e2e/screenshot.mjs http://127.0.0.1:8080/ ../../docs/img/viewer.png
import { chromium } from 'playwright-core';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const [url, out, extra = ''] = process.argv.slice(2);
if (!url || !out) {
  console.error('usage: node test/e2e/screenshot.mjs URL OUT.png [extra query]');
  process.exit(2);
}
const profile = mkdtempSync(join(tmpdir(), 'embody-shot-'));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: '/usr/bin/chromium',
  headless: true,
  viewport: { width: 1024, height: 576 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
try {
  const page = await context.newPage();
  page.on('pageerror', (e) => console.error('page error:', e.message));
  // extra: more query parameters, or a whole query when it starts with '?'
  const query = extra.startsWith('?') ? extra : `?autoconnect=1&room=demo&name=viewer&spectate=1&debug=1${extra ? `&${extra}` : ''}`;
  await page.goto(`${url}${query}`);
  await page.waitForFunction(() => window.__embody?.state().bodies > 0, null, { timeout: 20000 });
  await page.waitForTimeout(Number(process.env.SHOT_WAIT_MS ?? 4000));
  // Frame the bodies as they stand now (they walk): orbit camera in front, a little to the right.
  await page.evaluate(() => {
    const b = window.__embody.bodies();
    let x = 0, z = 0, r = 0;
    for (const o of b) { x += o.joints[0][0] / b.length; z += o.joints[0][2] / b.length; }
    for (const o of b) r = Math.max(r, Math.hypot(o.joints[0][0] - x, o.joints[0][2] - z));
    const d = Math.min(8, Math.max(4, r * 1.5 + 2.8));
    window.__embody.frameCamera(x + d * 0.3, 1.6 + d * 0.15, z + d * 0.95, x, 0.9, z);
  });
  if (process.env.SHOT_EVAL) await page.evaluate(process.env.SHOT_EVAL);
  await page.waitForTimeout(500);
  await page.screenshot({ path: out });
  console.log(JSON.stringify((await page.evaluate(() => window.__embody.state())).hud));
} finally {
  await context.close();
  rmSync(profile, { recursive: true, force: true });
}
