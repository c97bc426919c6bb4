// Scratch: how long the built app's worker takes to train a shared state (not part of the test).
// Usage: STATE='{"preset":"reach"}' LIMIT_S=900 node tests/browser/train_probe.mjs dist
// Prints the seconds from `neurohjr: ready` to each `trained`, every `run …` line and the last
// `stats` line, as JSON lines.
import { chromium } from 'playwright-core';
import { serveDist } from './serve.mjs';
import path from 'node:path';
const dist = path.resolve(process.argv[2] || 'dist');
const { base, server } = await serveDist(dist);
const state = Buffer.from(process.env.STATE || '{"preset":"reach"}').toString('base64url');
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
let ready = null;
let stats = null;
let done = null;
const out = (o) => console.log(JSON.stringify(o));
const since = () => (ready === null ? null : Number(((Date.now() - ready) / 1000).toFixed(2)));
page.on('console', (m) => {
  const t = m.text();
  if (t === 'neurohjr: ready') ready = Date.now();
  else if (t.startsWith('neurohjr: stats')) stats = t;
  else if (t.startsWith('neurohjr: state') || t.startsWith('neurohjr: run') || t.startsWith('neurohjr: worker')) out({ s: since(), line: t });
  else if (t.startsWith('neurohjr: trained')) { out({ s: since(), line: t }); done = t; }
  else if (t.startsWith('neurohjr: epoch') && /epoch \d*000 /.test(t)) out({ s: since(), line: t });
});
await page.goto(`${base}/?autotrain=1#s=${state}`);
const limit = Date.now() + 1000 * Number(process.env.LIMIT_S || 900);
while (!done && Date.now() < limit) await page.waitForTimeout(1000);
await page.waitForTimeout(Number(process.env.AFTER_MS || 8000));
out({ s: since(), trained: done, stats });
await browser.close();
server.close();
