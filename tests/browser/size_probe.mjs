// Scratch: screenshots of the built app at several viewport sizes, and the world view's place
// (`neurohjr: view`) at each (not part of the test). `SIZES='[[w,h,touch],…]' node size_probe.mjs DIST OUT`.
// Keeps the device scale factor 1: this Chromium's emulated factor does not reach
// `devicePixelContentBoxSize`, so eframe would draw at the wrong scale (an emulation artefact).
import { chromium } from 'playwright-core';
import { serveDist } from './serve.mjs';
import path from 'node:path';
import fs from 'node:fs';
const dist = path.resolve(process.argv[2] || 'dist');
const out = path.resolve(process.argv[3] || 'target/size-probe');
fs.mkdirSync(out, { recursive: true });
const { base, server } = await serveDist(dist);
const flags = ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'];
const sizes = JSON.parse(process.env.SIZES || '[[1366,768,false],[1024,700,false],[800,600,false],[390,844,true]]');
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: flags });
for (const [w, h, mobile] of sizes) {
  const page = await browser.newPage({ viewport: { width: w, height: h }, isMobile: mobile, hasTouch: mobile, deviceScaleFactor: 1 });
  const lines = [];
  page.on('console', (m) => lines.push(m.text()));
  await page.goto(base + '/' + (process.env.QUERY ?? ''));
  await page.waitForTimeout(Number(process.env.WAIT_MS || 6000));
  await page.screenshot({ path: `${out}/${w}x${h}.png` });
  console.log(w, h, lines.filter((l) => l.startsWith('neurohjr: view') || l.startsWith('neurohjr: ready') || l.includes('panic')).slice(-3));
  await page.close();
}
await browser.close();
server.close();
