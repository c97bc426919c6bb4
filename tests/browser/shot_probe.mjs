// Scratch: opens a shared state with ?autotrain=1, waits for `trained` and the runs, and
// screenshots the page (not part of the test). Usage: STATE='{…}' OUT=x.png node tests/browser/shot_probe.mjs dist
import { chromium } from 'playwright-core';
import { serveDist } from './serve.mjs';
import path from 'node:path';
const dist = path.resolve(process.argv[2] || 'dist');
const { base, server } = await serveDist(dist);
const state = Buffer.from(process.env.STATE || '{}').toString('base64url');
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
const lines = [];
page.on('console', (m) => { const t = m.text(); if (!t.startsWith('neurohjr: stats') && !t.startsWith('neurohjr: epoch')) { lines.push(t); console.log(t); } });
page.on('pageerror', (e) => console.log('pageerror', e.message));
await page.goto(`${base}/?autotrain=1#s=${state}`);
const limit = Date.now() + 1000 * Number(process.env.LIMIT_S || 240);
const runsAfterTrained = () => { const i = lines.findIndex((l) => l.startsWith('neurohjr: trained')); return i >= 0 && lines.slice(i).filter((l) => l.startsWith('neurohjr: run')).length >= 2; };
while (Date.now() < limit && !runsAfterTrained()) await page.waitForTimeout(500);
await page.waitForTimeout(1500);
await page.screenshot({ path: process.env.OUT || 'shot.png' });
await browser.close();
server.close();
