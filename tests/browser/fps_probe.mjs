// Scratch: fps of the built app under different Chromium flag sets (not part of the test).
import { chromium } from 'playwright-core';
import { serveDist } from './serve.mjs';
import path from 'node:path';
const dist = path.resolve(process.argv[2] || 'dist');
const { base, server } = await serveDist(dist);
const common = ['--no-sandbox', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'];
const sets = JSON.parse(process.env.SETS || '{"base":["--disable-gpu","--use-angle=swiftshader","--enable-unsafe-swiftshader"]}');
const query = process.env.QUERY ?? '?autotrain=1';
for (const [name, flags] of Object.entries(sets)) {
  const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: [...common, ...flags] });
  const page = await browser.newPage({ viewport: { width: Number(process.env.W || 1400), height: Number(process.env.H || 860) } });
  const stats = [];
  page.on('console', (m) => { const t = m.text(); if (t.startsWith('neurohjr: stats') || t.startsWith('neurohjr: renderer')) stats.push(t); });
  await page.goto(base + '/' + query);
  await page.waitForTimeout(Number(process.env.WAIT_MS || 15000));
  console.log(name, JSON.stringify(stats.slice(-3)));
  await browser.close();
}
server.close();
