// Drives the built web app (dist/) in headless Chromium through its documented log interface:
// ready, live training via ?autotrain=1 combined with a shared state, a mouse drag of an
// obstacle, a run of the controllers, a hostile link; checks screenshots are not blank and
// writes the measurements (load time, wasm size, fps, epochs/s) to $OUT_DIR/results.json.
//
// Usage: node tests/browser/app.test.mjs [dist dir] [out dir]
import { chromium } from 'playwright-core';
import { serveDist } from './serve.mjs';
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';

const dist = path.resolve(process.argv[2] || 'dist');
const outDir = path.resolve(process.argv[3] || 'target/browser-test');
fs.mkdirSync(outDir, { recursive: true });
const chromePath = process.env.CHROMIUM || '/usr/bin/chromium';
const TIMEOUT = Number(process.env.BROWSER_TEST_TIMEOUT_S || 240) * 1000;

function fail(msg) {
  console.error(`FAIL: ${msg}`);
  process.exitCode = 1;
  throw new Error(msg);
}

const httpErrors = [];
const { base, server } = await serveDist(dist, (p) => httpErrors.push(p));

// Decodes an 8-bit RGB(A) PNG (what Chromium writes) and says whether it shows something:
// many colours and no single colour over 90 % of the pixels.
function pngStats(buf) {
  let off = 8, w = 0, h = 0, ct = 0, idat = [];
  while (off < buf.length) {
    const len = buf.readUInt32BE(off), type = buf.toString('ascii', off + 4, off + 8);
    const data = buf.subarray(off + 8, off + 8 + len);
    if (type === 'IHDR') { w = data.readUInt32BE(0); h = data.readUInt32BE(4); ct = data[9]; }
    if (type === 'IDAT') idat.push(data);
    off += 12 + len;
  }
  const bpp = ct === 6 ? 4 : 3;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = w * bpp, img = Buffer.alloc(stride * h);
  for (let y = 0; y < h; y++) {
    const f = raw[y * (stride + 1)], src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= bpp ? img[y * stride + x - bpp] : 0, b = y > 0 ? img[(y - 1) * stride + x] : 0;
      const c = x >= bpp && y > 0 ? img[(y - 1) * stride + x - bpp] : 0;
      let v = src[x];
      if (f === 1) v += a; else if (f === 2) v += b; else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) { const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      img[y * stride + x] = v & 255;
    }
  }
  const counts = new Map();
  for (let i = 0; i < w * h; i += 7) {
    const k = (img[i * bpp] << 16) | (img[i * bpp + 1] << 8) | img[i * bpp + 2];
    counts.set(k, (counts.get(k) || 0) + 1);
  }
  const top = Math.max(...counts.values()) / [...counts.values()].reduce((s, x) => s + x, 0);
  return { width: w, height: h, colours: counts.size, topShare: top };
}

function checkScreenshot(file, what) {
  const s = pngStats(fs.readFileSync(file));
  console.log(`screenshot ${path.basename(file)}: ${s.width}x${s.height}, ${s.colours} colours, top colour ${(100 * s.topShare).toFixed(1)} %`);
  if (s.colours < 50 || s.topShare > 0.9) fail(`${what}: screenshot looks blank (${JSON.stringify(s)})`);
  return s;
}

const baseArgs = ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--use-angle=swiftshader', '--enable-unsafe-swiftshader'];
// No WebGPU adapter here: eframe's wgpu renderer falls back to WebGL2 (ANGLE on SwiftShader,
// software). WebGPU on SwiftShader's Vulkan was tried: with --disable-gpu its frames never reach
// the screenshots (blank), without it it is no faster (measured 3.2 fps).
const browser = await chromium.launch({ executablePath: chromePath, args: baseArgs });
const results = {};
// Console lines of a page, with waiters on them (fails on a console error).
function watch(page, tag) {
  const lines = [], errors = [], waiters = [];
  page.on('console', (m) => {
    const t = m.text();
    if (m.type() === 'error') errors.push(t);
    if (t.startsWith('neurohjr: ')) { lines.push({ t: Date.now(), text: t }); console.log(`  [${tag}] ${t}`); }
    for (const w of [...waiters]) w();
  });
  page.on('pageerror', (e) => { errors.push(`pageerror: ${e.message}`); for (const w of [...waiters]) w(); });
  page.on('response', (r) => { if (r.status() >= 400) errors.push(`HTTP ${r.status()} ${r.url()}`); });
  const waitFor = (pred, what, ms = TIMEOUT, from = 0) => new Promise((resolve, reject) => {
    const check = () => {
      const hit = lines.slice(from).find((l) => pred(l.text));
      const done = (f) => { waiters.splice(waiters.indexOf(check), 1); clearTimeout(timer); f(); };
      if (hit) done(() => resolve(hit));
      else if (errors.length) done(() => reject(new Error(`console error while waiting for ${what}: ${errors[0]}`)));
    };
    const timer = setTimeout(() => { waiters.splice(waiters.indexOf(check), 1); reject(new Error(`timed out waiting for ${what}`)); }, ms);
    waiters.push(check);
    check();
  });
  return { lines, errors, waitFor };
}
const median = (xs) => { const v = [...xs].sort((a, b) => a - b); return v.length ? v[Math.floor(v.length / 2)] : NaN; };
const statsRe = /^neurohjr: stats fps=([\d.]+) epochs_per_s=([\d.]+) step_ms=([\d.]+) app_ms=([\d.]+) training=(true|false)$/;
try {
  // The live loop, as a new user meets it: the default world with ?autotrain=1 at 1280 x 800,
  // training in the compute worker to the preset's 1500 epochs; then a drag onto the route and
  // the retrained network's route coming back by itself.
  {
    const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
    const page = await ctx.newPage();
    const { lines, errors, waitFor } = watch(page, 'live');
    const t0 = Date.now();
    await page.goto(`${base}/index.html?autotrain=1&stats=1`);
    const ready = await waitFor((t) => t === 'neurohjr: ready', 'ready');
    results.live_page_load_to_ready_ms = ready.t - t0;
    await waitFor((t) => t === 'neurohjr: worker ready', 'worker ready', 60000);
    const trained = await waitFor((t) => t === 'neurohjr: trained epochs=1500', 'trained epochs=1500', TIMEOUT);
    results.ready_to_trained_1500_s = (trained.t - ready.t) / 1000;
    const trainingFps = lines.filter((l) => l.t <= trained.t).map((l) => l.text.match(statsRe)).filter((m) => m && m[5] === 'true').map((m) => Number(m[1]));
    results.fps_training_1280x800 = median(trainingFps);
    // The idle frame rate at the same size (stats=1 repaints continuously).
    const at = lines.length;
    await waitFor((t) => { const m = t.match(statsRe); return m && m[5] === 'false'; }, 'idle stats', 60000, at);
    const idle2 = await waitFor((t) => { const m = t.match(statsRe); return m && m[5] === 'false'; }, 'second idle stats', 60000, lines.length);
    const idleFps = lines.slice(at).map((l) => l.text.match(statsRe)).filter((m) => m && m[5] === 'false').map((m) => Number(m[1]));
    results.fps_idle_1280x800 = median(idleFps);
    results.fps_training_over_idle = results.fps_training_1280x800 / results.fps_idle_1280x800;
    void idle2;
    // Drag obstacle 0 onto the straight line to the goal (its projection on the start-goal line).
    const hash = await page.evaluate(() => location.hash);
    const st = JSON.parse(Buffer.from(hash.replace(/^#s=/, ''), 'base64url').toString());
    const sc = st.scenario;
    const [sx0, sy0] = sc.start, [gx, gy] = sc.goal, o = sc.obstacles[0];
    const dx = gx - sx0, dy = gy - sy0, k = ((o[0] - sx0) * dx + (o[1] - sy0) * dy) / (dx * dx + dy * dy);
    const target = [sx0 + k * dx, sy0 + k * dy];
    const vl = [...lines].reverse().find((l) => l.text.startsWith('neurohjr: view ')).text.split(' ').slice(2).map(Number);
    const toScreen = (p) => [vl[0] + (p[0] / vl[5]) * (vl[2] - vl[0]), vl[3] - (p[1] / vl[6]) * (vl[3] - vl[1])];
    const [ax, ay] = toScreen(o), [bx, by] = toScreen(target);
    await page.mouse.move(ax, ay);
    await page.mouse.down();
    for (let i = 1; i <= 10; i++) { await page.mouse.move(ax + ((bx - ax) * i) / 10, ay + ((by - ay) * i) / 10); await page.waitForTimeout(30); }
    const editFrom = lines.length;
    await page.mouse.up();
    const up = Date.now();
    const edit = await waitFor((t) => t.startsWith('neurohjr: edit move obstacle 0 to'), 'drag edit', 30000, editFrom);
    results.live_drag_logged_ms = edit.t - up;
    const editIdx = lines.indexOf(edit);
    const epochLine = await waitFor((t) => /^neurohjr: epoch \d+ loss/.test(t), 'retraining after the drag', 30000, editIdx);
    const e1 = Number(epochLine.text.split(' ')[2]);
    if (!(e1 > 1500)) fail(`retraining did not continue from epoch 1500: ${epochLine.text}`);
    results.drag_to_first_retrain_epoch_line_s = (epochLine.t - up) / 1000;
    const runRe = /^neurohjr: run neurohjr reached=(true|false) time=([\d.]+) length=([\d.]+) epoch=(\d+)$/;
    const reach = await waitFor((t) => { const m = t.match(runRe); return m && m[1] === 'true' && Number(m[4]) > 1500; }, 'a live run on retrained weights reaching the goal', 120000, editIdx);
    results.drag_to_retrained_run_reached_s = (reach.t - up) / 1000;
    results.retrained_run = reach.text;
    const liveRuns = lines.slice(editIdx).filter((l) => runRe.test(l.text)).length;
    results.live_runs_after_drag = liveRuns;
    await waitFor((t) => t === 'neurohjr: trained epochs=1800', 'retrain budget end (trained epochs=1800)', 120000, editIdx);
    // The mouse off the world, so the picture (docs/app.png) has no hover box.
    await page.mouse.move(5, 795);
    await page.waitForTimeout(1500);
    const shot = path.join(outDir, 'live.png');
    await page.screenshot({ path: shot });
    results.screenshot_live = checkScreenshot(shot, 'live loop');
    if (errors.length) fail(`live loop: console errors ${errors.join(' | ')}`);
    await ctx.close();
  }

  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  const lines = [];
  const errors = [];
  const waiters = [];
  page.on('console', (m) => {
    const t = m.text();
    if (m.type() === 'error') errors.push(t);
    if (t.startsWith('neurohjr: ')) {
      lines.push({ t: Date.now(), text: t });
      if (!t.startsWith('neurohjr: stats')) console.log(`  [page] ${t}`);
      else console.log(`  [page] ${t}`);
    }
    for (const w of [...waiters]) w();
  });
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  page.on('response', (r) => { if (r.status() >= 400) errors.push(`HTTP ${r.status()} ${r.url()}`); });
  const waitFor = (pred, what, ms = TIMEOUT) => new Promise((resolve, reject) => {
    const check = () => {
      const hit = lines.find((l) => pred(l.text));
      if (hit) { waiters.splice(waiters.indexOf(check), 1); clearTimeout(timer); resolve(hit); }
      if (errors.length) { waiters.splice(waiters.indexOf(check), 1); clearTimeout(timer); reject(new Error(`console error while waiting for ${what}: ${errors[0]}`)); }
    };
    const timer = setTimeout(() => { waiters.splice(waiters.indexOf(check), 1); reject(new Error(`timed out waiting for ${what}`)); }, ms);
    waiters.push(check);
    check();
  });

  // A shared state: two obstacles, seed 5, combined with the autotrain flag.
  // 20 000 epochs: training is still running for every measurement below.
  const state = { scenario: { obstacles: [[20, 20], [30, 31]] }, seed: 5, epochs: 20000 };
  const payload = Buffer.from(JSON.stringify(state)).toString('base64url');
  const t0 = Date.now();
  await page.goto(`${base}/index.html?autotrain=1#s=${payload}`);
  const ready = await waitFor((t) => t === 'neurohjr: ready', 'ready');
  results.page_load_to_ready_ms = ready.t - t0;
  const renderer = lines.find((l) => l.text.startsWith('neurohjr: renderer '));
  results.renderer = renderer ? renderer.text.slice('neurohjr: renderer '.length) : 'unknown';
  const view = await waitFor((t) => t.startsWith('neurohjr: view '), 'view line');

  // Training: a falling loss.
  const epochRe = /^neurohjr: epoch (\d+) loss (-?[\d.e+-]+)$/;
  const first = await waitFor((t) => epochRe.test(t), 'first epoch line');
  const firstLoss = Number(first.text.match(epochRe)[2]);
  const later = await waitFor((t) => { const m = t.match(epochRe); return m && Number(m[1]) >= 300; }, 'epoch 300');
  const laterLoss = Number(later.text.match(epochRe)[2]);
  console.log(`loss ${firstLoss} -> ${laterLoss}`);
  if (!(laterLoss < firstLoss)) fail(`loss did not fall: ${firstLoss} -> ${laterLoss}`);
  const e0 = Number(first.text.match(epochRe)[1]), e1 = Number(later.text.match(epochRe)[1]);
  results.epochs_per_s_log = (e1 - e0) / ((later.t - first.t) / 1000);
  const shot1 = path.join(outDir, 'training.png');
  await page.screenshot({ path: shot1 });
  results.screenshot_training = checkScreenshot(shot1, 'training');

  // Drag obstacle 0 from (20, 20) by +4 m in x with the mouse.
  // The latest view line: the layout settles over the first frames.
  const lastView = [...lines].reverse().find((l) => l.text.startsWith('neurohjr: view ')) || view;
  const v = lastView.text.split(' ').slice(2).map(Number); // x0 y0 x1 y1 "world" W H
  const [x0, y0, x1, y1] = v; const W = v[5], H = v[6];
  const toScreen = (p) => [x0 + (p[0] / W) * (x1 - x0), y1 - (p[1] / H) * (y1 - y0)];
  const [sx, sy] = toScreen([20, 20]);
  const [tx, ty] = toScreen([24, 20]);
  await page.mouse.move(sx, sy);
  await page.mouse.down();
  for (let k = 1; k <= 12; k++) {
    await page.mouse.move(sx + ((tx - sx) * k) / 12, sy + ((ty - sy) * k) / 12);
    await page.waitForTimeout(40);
  }
  await page.mouse.up();
  const upAt = Date.now();
  const edit = await waitFor((t) => t.startsWith('neurohjr: edit move obstacle 0 to'), 'drag edit', 30000);
  results.drag_while_training_logged_ms = edit.t - upAt;
  const m = edit.text.match(/\(([\d.]+), ([\d.]+)\)/);
  if (!m || Math.abs(Number(m[1]) - 24) > 0.6 || Math.abs(Number(m[2]) - 20) > 0.6) fail(`obstacle landed at ${edit.text}`);

  // Training continues from the warm weights after the edit.
  const after = lines.length;
  await waitFor((t) => epochRe.test(t) && lines.findIndex((l) => l.text === t) >= after, 'epoch line after the edit');

  // fps while training (the app's own meter, over its last 120 frames).
  const editIdx = lines.indexOf(edit);
  const stats = await waitFor((t) => t.startsWith('neurohjr: stats ') && lines.findIndex((l) => l.text === t) > editIdx, 'stats line after the edit');
  const sm = stats.text.match(/fps=([\d.]+) epochs_per_s=([\d.]+)/);
  if (!statsRe.test(stats.text)) fail(`malformed stats line ${stats.text}`);
  results.fps_training = Number(sm[1]);
  results.epochs_per_s = Number(sm[2]);

  // Run the controllers (keyboard shortcut R on the canvas) and wait for both result lines.
  await page.keyboard.press('KeyR');
  const runRe = /^neurohjr: run (neurohjr|hjr) reached=(true|false) time=([\d.]+) length=([\d.]+)( epoch=\d+)?$/;
  const r1 = await waitFor((t) => t.startsWith('neurohjr: run hjr '), 'hjr run', 60000);
  if (!runRe.test(r1.text)) fail(`malformed run line ${r1.text}`);
  if (!r1.text.includes('reached=true')) fail(`grid HJR did not reach the goal: ${r1.text}`);
  await waitFor((t) => t.startsWith('neurohjr: run neurohjr '), 'neurohjr run', 60000);
  await page.waitForTimeout(3000);
  const shot2 = path.join(outDir, 'run.png');
  await page.screenshot({ path: shot2 });
  results.screenshot_run = checkScreenshot(shot2, 'run');
  // Save PNG (key S): a download of a non-blank PNG of the world view.
  const download = page.waitForEvent('download', { timeout: 30000 });
  await page.keyboard.press('KeyS');
  const dl = await download;
  const pngFile = path.join(outDir, 'export.png');
  await dl.saveAs(pngFile);
  if (dl.suggestedFilename() !== 'neurohjr-view.png') fail(`download named ${dl.suggestedFilename()}`);
  results.export_png = checkScreenshot(pngFile, 'exported PNG');

  // The address bar follows the state: it carries the moved obstacle.
  const hash = await page.evaluate(() => location.hash);
  const shared = JSON.parse(Buffer.from(hash.replace(/^#s=/, ''), 'base64url').toString());
  const o0 = shared.scenario.obstacles[0];
  if (Math.abs(o0[0] - 24) > 0.6 || Math.abs(o0[1] - 20) > 0.6) fail(`URL state has obstacle 0 at ${o0}`);
  if (!(await page.evaluate(() => location.search)).includes('autotrain=1')) fail('query lost');

  // Persistence: the page without a link restores the edited world from storage (and
  // autotrain works without a shared state too).
  const before = lines.length;
  await page.goto(`${base}/index.html?autotrain=1`);
  const st = await waitFor((t) => t.startsWith('neurohjr: state ') && lines.findIndex((l) => l.text === t) >= before, 'state line after reload', 60000);
  if (!st.text.startsWith('neurohjr: state storage obstacles=2 ')) fail(`not restored from storage: ${st.text}`);
  if (errors.length) fail(`console errors: ${errors.join(' | ')}`);

  // A hostile link: garbage payload. The app must start with the default scenario, say why,
  // and raise no error.
  const page2 = await browser.newPage({ viewport: { width: 1000, height: 700 } });
  const lines2 = [];
  const errors2 = [];
  page2.on('console', (m2) => { if (m2.type() === 'error') errors2.push(m2.text()); lines2.push(m2.text()); });
  page2.on('pageerror', (e) => errors2.push(e.message));
  await page2.goto(`${base}/index.html#s=${'%00'.repeat(10)}!!not-base64&autotrain=0`);
  const deadline = Date.now() + 60000;
  while (!lines2.includes('neurohjr: ready') && Date.now() < deadline) await page2.waitForTimeout(200);
  if (!lines2.includes('neurohjr: ready')) fail('hostile link: app did not start');
  if (!lines2.some((l) => l.startsWith('neurohjr: refused link'))) fail('hostile link: no refusal message');
  if (errors2.length) fail(`hostile link: errors ${errors2.join(' | ')}`);
  const overlay = await page2.evaluate(() => document.getElementById('error').className);
  if (overlay === 'shown') fail('hostile link: error overlay shown');

  // The panic overlay: `?selftest=panic` panics on the first frame; the page must show the
  // overlay with the panic's message instead of a frozen canvas.
  const page3 = await browser.newPage({ viewport: { width: 800, height: 600 } });
  await page3.goto(`${base}/index.html?selftest=panic`);
  const panicDeadline = Date.now() + 60000;
  let panicText = '';
  while (Date.now() < panicDeadline) {
    const el = await page3.evaluate(() => { const e = document.getElementById('error'); return { c: e.className, t: e.textContent }; });
    if (el.c === 'shown') { panicText = el.t; break; }
    await page3.waitForTimeout(200);
  }
  if (!panicText.includes('selftest=panic')) fail(`panic overlay not shown (text: ${JSON.stringify(panicText)})`);
  await page3.screenshot({ path: path.join(outDir, 'panic.png') });
  console.log(`panic overlay: ${JSON.stringify(panicText.slice(0, 120))}`);
  results.panic_overlay = true;
  await page3.close();

  // fps at a smaller window (software rendering cost grows with the pixel count).
  const beforeResize = lines.length;
  await page.setViewportSize({ width: 800, height: 600 });
  const resizedAt = lines.length;
  // The second stats line after the resize: the meters cover the last 3 s.
  const small = await waitFor((t) => t.startsWith('neurohjr: stats ') && lines.filter((l, i) => i >= resizedAt && l.text.startsWith('neurohjr: stats ')).length >= 2 && lines.findIndex((l) => l.text === t) > lines.findIndex((l, i) => i >= resizedAt && l.text.startsWith('neurohjr: stats ')), 'stats at 800x600');
  const g = small.text.match(/fps=([\d.]+) epochs_per_s=([\d.]+)/);
  results.fps_training_800x600 = Number(g[1]);
  results.epochs_per_s_800x600 = Number(g[2]);
  // A narrow window (below 900 points) hides the side panels: the world keeps most of the
  // smaller side instead of the sliver left beside two panels (3.5 px at 800 x 600 before).
  const viewRe = /^neurohjr: view ([\d.-]+) ([\d.-]+) ([\d.-]+) ([\d.-]+) world/;
  const narrowView = [...lines.slice(beforeResize)].reverse().find((l) => viewRe.test(l.text));
  if (!narrowView) fail('800x600: no view line after the resize');
  const nv = narrowView.text.match(viewRe).slice(1).map(Number);
  results.narrow_world_800x600_px = nv[2] - nv[0];
  if (!(nv[2] - nv[0] >= 0.6 * 600) || nv[0] < 0 || nv[2] > 800) fail(`800x600: the world is ${narrowView.text}`);
  const shotN = path.join(outDir, 'narrow.png');
  await page.screenshot({ path: shotN });
  results.screenshot_narrow = checkScreenshot(shotN, 'narrow window');

  // NeuroHJR-T in the browser: a shared state with the `reach` preset trains in the worker like
  // the others, its heatmap is T_nn, and the NeuroHJR run drives the learned time's policy. The
  // page above stops first (its worker would share the cores).
  await page.close();
  {
    const pageT = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    const { errors: errorsT, waitFor: waitT } = watch(pageT, 'reach');
    const reachState = { scenario: { obstacles: [[14, 14], [26, 27]] }, preset: 'reach', epochs: 300, seed: 11, n_collocation: 4000, n_boundary: 2000 };
    const reachPayload = Buffer.from(JSON.stringify(reachState)).toString('base64url');
    const tT = Date.now();
    await pageT.goto(`${base}/index.html?autotrain=1#s=${reachPayload}`);
    await waitT((t) => t === 'neurohjr: ready', 'reach: ready', 60000);
    const doneT = await waitT((t) => t === 'neurohjr: trained epochs=300', 'reach: trained epochs=300', 300000);
    results.reach_ready_to_trained_300_s = (doneT.t - tT) / 1000;
    const runT = await waitT((t) => /^neurohjr: run neurohjr reached=(true|false) time=[\d.]+ length=[\d.]+ epoch=3\d\d$/.test(t), 'reach: a NeuroHJR-T run on the trained weights', 180000);
    console.log(`reach: ${runT.text} (${results.reach_ready_to_trained_300_s} s to 300 epochs)`);
    const shotT = path.join(outDir, 'reach.png');
    await pageT.screenshot({ path: shotT });
    results.screenshot_reach = checkScreenshot(shotT, 'reach');
    if (errorsT.length) fail(`reach: console errors ${errorsT.join(' | ')}`);
    await pageT.close();
  }

  // Sizes of what was served: the UI module and the worker's.
  for (const f of fs.readdirSync(dist).filter((f) => f.endsWith('.wasm'))) {
    const bytes = fs.readFileSync(path.join(dist, f));
    const key = f.startsWith('neurohjr-worker') ? 'worker' : 'ui';
    results[`wasm_${key}_file`] = f;
    results[`wasm_${key}_bytes`] = bytes.length;
    results[`wasm_${key}_gzip_bytes`] = zlib.gzipSync(bytes, { level: 9 }).length;
  }
  if (!results.wasm_worker_bytes) fail('no worker module in dist/');
  fs.writeFileSync(path.join(outDir, 'results.json'), JSON.stringify(results, null, 2));
  console.log(JSON.stringify(results));
  console.log('browser test passed');
} catch (e) {
  console.error(`FAIL: ${e.message}`);
  process.exitCode = 1;
} finally {
  await browser.close();
  server.close();
}
