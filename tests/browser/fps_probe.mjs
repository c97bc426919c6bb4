// Scratch: fps of the built app under different Chromium flag sets (not part of the test).
import { chromium } from 'playwright-core';
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
const dist = path.resolve(process.argv[2] || 'dist');
const types = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.svg': 'image/svg+xml', '.json': 'application/json' };
const server = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://127.0.0.1');
  let p = path.join(dist, decodeURIComponent(url.pathname));
  if (fs.existsSync(p) && fs.statSync(p).isDirectory()) p = path.join(p, 'index.html');
  if (!fs.existsSync(p)) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { 'Content-Type': types[path.extname(p)] || 'application/octet-stream' });
  fs.createReadStream(p).pipe(res);
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const base = `http://127.0.0.1:${server.address().port}`;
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
