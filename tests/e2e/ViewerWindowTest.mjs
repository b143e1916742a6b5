// slabcast-view in a real window under Xvfb against a real slabcast-server on 127.0.0.1: the viewer's
// own framebuffer screenshots (--screenshot-dir) show the stereo compositions as they should be
// (anaglyph red = left eye, green and blue = right; row-interlaced even rows = left, odd = right;
// side-by-side halves), keys switch them, a mouse drag through xdotool changes the view, and after
// the server restarts the viewer reconnects and restores its view.
// Nothing here waits on time: each step waits (bounded) for the screenshot its input causes, and the
// drag's result is the first screenshot the viewer marks settled (the final pair for its newest
// command, no input waiting, the button up), however the drag's events were spread out in time.
// Usage: node ViewerWindowTest.mjs VIEWER_PATH SERVER_PATH. Exits 0 when every check passes, 1 when
// one fails, 77 (ctest's skip) when Xvfb or xdotool is missing.
import { execFileSync, spawn } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, readdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

import { readPng } from './png.mjs';
import { startServer } from './ServerLauncher.mjs';

const SKIP = 77;
const [viewerPath, serverPath] = process.argv.slice(2);
const which = (p) => ['/usr/bin', '/usr/local/bin', '/bin'].map((d) => join(d, p)).find((f) => existsSync(f));
const xvfb = which('Xvfb');
const xdotool = which('xdotool');
if (!xvfb || !xdotool) {
  console.log('SKIP: Xvfb or xdotool is not installed (apt-get install xvfb xdotool)');
  process.exit(SKIP);
}

let passed = 0;
let failed = 0;
function check(condition, what) {
  if (condition) passed++;
  else failed++;
  console.log(`${condition ? 'ok  ' : 'FAIL'} ${what}`);
}

// Xvfb tells the display it took on the fd given to -displayfd, once it accepts clients.
function startXvfb() {
  return new Promise((resolve, reject) => {
    const child = spawn(xvfb, ['-displayfd', '3', '-screen', '0', '640x480x24', '-nolisten', 'tcp'], {
      stdio: ['ignore', 'ignore', 'pipe', 'pipe'],
    });
    let text = '';
    const timer = setTimeout(() => reject(new Error('Xvfb did not report a display in 30 s')), 30000);
    child.stdio[3].on('data', (d) => {
      text += d;
      if (text.includes('\n')) {
        clearTimeout(timer);
        resolve({ display: `:${text.trim()}`, child });
      }
    });
    child.on('exit', (code) => reject(new Error(`Xvfb exited with ${code}`)));
  });
}

const dir = mkdtempSync(join(tmpdir(), 'slabcast-view-window-'));
const VIEW = JSON.stringify({ image: { width: 96, height: 96 }, slab: { thickness_mm: 40 }, stereo: { parallax_deg: 4 } });
let x;
let server;
let viewer;
let viewerLog = '';
try {
  x = await startXvfb();
  server = await startServer(serverPath, ['--volume', 'phantom:64x64x16', '--backend', 'reference']);
  const env = { ...process.env, DISPLAY: x.display };
  viewer = spawn(viewerPath, [`ws://127.0.0.1:${server.port}`, '--stereo', 'left', '--no-overlay', '--width', '320',
    '--height', '240', '--screenshot-dir', dir, '--view', VIEW], { env, stdio: ['ignore', 'pipe', 'pipe'] });
  viewer.stdout.on('data', (d) => (viewerLog += d));
  viewer.stderr.on('data', (d) => (viewerLog += d));
  let exited = null;
  viewer.on('exit', (code) => (exited = code));

  let seen = 0;
  // The next screenshot in order, with its sidecar (screen-NNNN.json, written after its PNG), within a
  // timeout.
  async function nextShot(what, timeoutMs = 30000) {
    const deadline = Date.now() + timeoutMs;
    while (Date.now() < deadline) {
      if (exited !== null) throw new Error(`slabcast-view exited with ${exited}:\n${viewerLog}`);
      const names = readdirSync(dir).filter((n) => /^screen-\d+\.json$/.test(n)).sort();
      if (names.length > seen) {
        const name = names[seen];
        seen++;
        const meta = JSON.parse(readFileSync(join(dir, name), 'utf8'));
        return { meta, image: readPng(readFileSync(join(dir, name.replace('.json', '.png')))) };
      }
      await new Promise((r) => setTimeout(r, 50)); // polling for a file, bounded by the deadline
    }
    throw new Error(`no screenshot for ${what} within ${timeoutMs} ms:\n${viewerLog}`);
  }
  // Screenshots in order until one the viewer marks settled: its picture answers every input so far.
  async function settledShot(what, timeoutMs = 30000) {
    const deadline = Date.now() + timeoutMs;
    for (let unsettled = 0; ; unsettled++) {
      const shot = await nextShot(what, Math.max(1, deadline - Date.now()));
      if (shot.meta.settled) return { ...shot, unsettled };
    }
  }
  const xdo = (...args) => execFileSync(xdotool, args, { env, timeout: 20000 }).toString().trim();
  const px = (img, x0, y0, c) => img.data[(y0 * img.width + x0) * img.channels + c];
  // The largest difference of channel ca of a and cb of b over the pixels keep(y, x) accepts.
  const maxDiff = (a, ca, b, cb, keep = () => true) => {
    let worst = 0;
    for (let y = 0; y < a.height; y++) {
      for (let x1 = 0; x1 < a.width; x1++) {
        if (keep(y, x1)) worst = Math.max(worst, Math.abs(px(a, x1, y, ca) - px(b, x1, y, cb)));
      }
    }
    return worst;
  };
  const bright = (img, keep) => {
    let n = 0;
    for (let y = 0; y < img.height; y++) for (let x1 = 0; x1 < img.width; x1++) if (keep(y, x1) && px(img, x1, y, 0) > 20) n++;
    return n;
  };

  const left = await nextShot('the first final pair');
  check(left.meta.stereo === 'left' && left.meta.final && left.meta.settled,
    `a final pair in the window, answering the open (${JSON.stringify(left.meta.stereo)}, seq ${left.meta.seq}/${left.meta.view_seq})`);
  const windowId = xdo('search', '--sync', '--name', 'slabcast-view').split('\n')[0];
  xdo('windowfocus', '--sync', windowId);
  const key = async (k, mode) => {
    xdo('key', '--window', windowId, k);
    const shot = await nextShot(`key ${k}`);
    check(shot.meta.stereo === mode, `key ${k} switches to ${mode} (${shot.meta.stereo})`);
    return shot;
  };
  const right = await key('r', 'right');
  check(maxDiff(left.image, 0, right.image, 0) > 30, 'the eyes differ (parallax)');
  const anaglyph = await key('a', 'anaglyph');
  const r0 = maxDiff(anaglyph.image, 0, left.image, 0);
  const g0 = maxDiff(anaglyph.image, 1, right.image, 1);
  const b0 = maxDiff(anaglyph.image, 2, right.image, 2);
  check(r0 <= 1 && g0 <= 1 && b0 <= 1, `anaglyph: red = left eye, green and blue = right eye (${r0}, ${g0}, ${b0})`);
  const rows = await key('i', 'row-interlaced');
  const even = maxDiff(rows.image, 0, left.image, 0, (y) => y % 2 === 0);
  const odd = maxDiff(rows.image, 0, right.image, 0, (y) => y % 2 === 1);
  check(even <= 1 && odd <= 1, `row-interlaced: even rows left, odd rows right (${even}, ${odd})`);
  const swapped = await (async () => {
    xdo('key', '--window', windowId, 'e');
    return nextShot('eye swap');
  })();
  check(swapped.meta.swap === true && maxDiff(swapped.image, 0, right.image, 0, (y) => y % 2 === 0) <= 1,
    'eye swap: even rows show the right eye');
  xdo('key', '--window', windowId, 'e');
  await nextShot('swap back');
  const sbs = await key('b', 'side-by-side');
  check(maxDiff(sbs.image, 0, left.image, 0) > 30, 'side-by-side differs from left only');
  const halfW = sbs.image.width / 2;
  check(bright(sbs.image, (y, x1) => x1 < halfW) > 50 && bright(sbs.image, (y, x1) => x1 >= halfW) > 50,
    'side-by-side: both halves show an eye');
  const tb = await key('b', 'top-bottom');
  const halfH = tb.image.height / 2;
  check(bright(tb.image, (y) => y < halfH) > 50 && bright(tb.image, (y) => y >= halfH) > 50,
    'top-bottom: both halves show an eye');
  await key('i', 'row-interlaced');
  const columns = await key('i', 'column-interlaced');
  const evenColumns = maxDiff(columns.image, 0, left.image, 0, (y, x1) => x1 % 2 === 0);
  const oddColumns = maxDiff(columns.image, 0, right.image, 0, (y, x1) => x1 % 2 === 1);
  check(evenColumns <= 1 && oddColumns <= 1, `column-interlaced: even columns left, odd right (${evenColumns}, ${oddColumns})`);
  const checker = await key('c', 'checkerboard');
  const cl = maxDiff(checker.image, 0, left.image, 0, (y, x1) => (x1 + y) % 2 === 0);
  const cr = maxDiff(checker.image, 0, right.image, 0, (y, x1) => (x1 + y) % 2 === 1);
  check(cl <= 1 && cr <= 1, `checkerboard: (x + y) even left, odd right (${cl}, ${cr})`);
  await key('a', 'anaglyph');
  const magenta = await key('a', 'anaglyph');
  const gm = [maxDiff(magenta.image, 1, left.image, 0), maxDiff(magenta.image, 0, right.image, 0),
    maxDiff(magenta.image, 2, right.image, 0)];
  check(magenta.meta.mask === 'green-magenta' && Math.max(...gm) <= 1,
    `anaglyph green-magenta: green = left, red and blue = right (${gm.join(', ')})`);

  await key('l', 'left');
  // Xvfb offers no stereo visual: quad-buffer says so and falls back to anaglyph.
  await key('q', 'anaglyph');
  // Its stderr may reach us after the screenshot: wait for the sentence, bounded.
  const saysSo = async (pattern, timeoutMs = 10000) => {
    const deadline = Date.now() + timeoutMs;
    while (!pattern.test(viewerLog) && Date.now() < deadline) await new Promise((r) => setTimeout(r, 50));
    return pattern.test(viewerLog);
  };
  check(await saysSo(/quad-buffered stereo needs a stereo visual/), 'quad-buffer without a stereo visual says so');
  await key('l', 'left');
  const before = left.meta.view.window;
  xdo('mousemove', '--window', windowId, '160', '120');
  xdo('mousedown', '1');
  for (let i = 1; i <= 8; i++) xdo('mousemove', '--window', windowId, String(160 - 10 * i), String(120 - 6 * i));
  xdo('mouseup', '1');
  // Under load the moves come far apart and a final pair may arrive mid-drag; its screenshot is not
  // settled. The settled one answers the whole drag.
  const dragged = await settledShot('the end of the drag');
  const after = dragged.meta.view.window;
  check(after.width < before.width && after.level < before.level,
    `a drag changes window/level (${before.width}/${before.level} -> ${after.width.toFixed(0)}/${after.level.toFixed(0)}; ` +
    `${dragged.unsettled} screenshot(s) mid-drag)`);
  check(maxDiff(dragged.image, 0, left.image, 0) > 20, 'the picture changes after the drag');

  // The server goes away and comes back on the same port: the viewer reconnects with back-off and
  // opens with its whole view, so the new server's first pair is the dragged picture again.
  const port = server.port;
  await server.stop();
  server = null;
  server = await startServer(serverPath, ['--volume', 'phantom:64x64x16', '--backend', 'reference'], 60000, port);
  const restored = await nextShot('the pair after reconnecting', 60000);
  check(restored.meta.frame_id < dragged.meta.frame_id, `a new session (frame ${restored.meta.frame_id})`);
  check(restored.meta.settled && restored.meta.view_seq > dragged.meta.view_seq,
    `the first pair after reconnecting answers the reopen (seq ${restored.meta.seq}/${restored.meta.view_seq})`);
  check(restored.meta.view.window.width === after.width && restored.meta.view.window.level === after.level,
    `the view is restored after reconnecting (${restored.meta.view.window.width.toFixed(0)}/${restored.meta.view.window.level.toFixed(0)})`);
  const restoredDiff = maxDiff(restored.image, 0, dragged.image, 0);
  check(restoredDiff <= 1, `the same picture after reconnecting (max difference ${restoredDiff})`);
} catch (e) {
  failed++;
  console.log(`FAIL ${e.stack || e}`);
} finally {
  if (viewer && viewer.exitCode === null) viewer.kill('SIGTERM');
  if (server) await server.stop();
  if (x) x.child.kill('SIGTERM');
  rmSync(dir, { recursive: true, force: true });
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
