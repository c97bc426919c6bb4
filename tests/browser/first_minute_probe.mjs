// Scratch: follows the README's "first minute" in headless Chromium on a built dist/: opens the
// page without a link, presses Space, waits for training, drags the obstacle nearest the route's
// middle, waits for the retrained route, and screenshots each stage into OUT_DIR.
// Usage: OUT_DIR=dir node tests/browser/first_minute_probe.mjs dist
import { chromium } from 'playwright-core';
import { serveDist } from './serve.mjs';
import path from 'node:path';
const dist = path.resolve(process.argv[2] || 'dist');
const out = process.env.OUT_DIR || '.';
const { base, server } = await serveDist(dist);
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
const page = await ctx.newPage();
const lines = [];
page.on('console', (m) => { const t = m.text(); if (t.startsWith('neurohjr: ')) { lines.push({ t: Date.now(), text: t }); if (!t.startsWith('neurohjr: stats')) console.log(t); } });
page.on('pageerror', (e) => console.log('pageerror', e.message));
const waitFor = async (pred, ms) => { const end = Date.now() + ms; while (Date.now() < end) { const h = lines.find((l) => pred(l.text)); if (h) return h; await page.waitForTimeout(200); } throw new Error('timeout'); };
await page.goto(`${base}/index.html`);
await waitFor((t) => t === 'neurohjr: ready', 60000);
await page.waitForTimeout(2000);
await page.screenshot({ path: path.join(out, '1-open.png') });
await page.keyboard.press('Space');
await waitFor((t) => t.startsWith('neurohjr: trained'), 240000);
await page.waitForTimeout(3000);
await page.screenshot({ path: path.join(out, '2-trained.png') });
const view = [...lines].reverse().find((l) => l.text.startsWith('neurohjr: view '));
const v = view.text.split(' ').slice(2).map(Number);
const [x0, y0, x1, y1] = v; const W = v[5], H = v[6];
const toScreen = (p) => [x0 + (p[0] / W) * (x1 - x0), y1 - (p[1] / H) * (y1 - y0)];
// The obstacle to drag, OBST=x,y (default: one of scenario-1's beside the diagonal), to TO=x,y.
const obst = (process.env.OBST || '18.83,21.33').split(',').map(Number);
const to = (process.env.TO || `${obst[0] - 3},${obst[1] + 3}`).split(',').map(Number);
const [sx, sy] = toScreen(obst); const [tx, ty] = toScreen(to);
const from = lines.length;
await page.mouse.move(sx, sy); await page.waitForTimeout(700); await page.mouse.down(); await page.waitForTimeout(700);
for (let k = 1; k <= 10; k++) { await page.mouse.move(sx + ((tx - sx) * k) / 10, sy + ((ty - sy) * k) / 10); await page.waitForTimeout(40); }
await page.mouse.up();
await page.mouse.move(5, 795);
await waitFor((t) => t.startsWith('neurohjr: trained') && lines.findIndex((l) => l.text === t) >= from, 120000).catch(() => console.log('no retrain end'));
await page.waitForTimeout(3000);
await page.screenshot({ path: path.join(out, '3-dragged.png') });
await browser.close();
server.close();
