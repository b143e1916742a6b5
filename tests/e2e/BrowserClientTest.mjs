// The browser client in Debian's Chromium (headless, driven by playwright-core) against a real
// slabcast-server on 127.0.0.1: the page loads, connects and shows a pair; a drag changes the window
// and the pair; stereo modes compose the eyes as they should, checked on screenshot pixels; the h264
// stream decodes with WebCodecs, and a browser without it gets jpeg (BrowserVideoChecks.mjs).
// Usage: node BrowserClientTest.mjs SERVER_PATH WEB_ROOT. Exits 0 when every check passes, 1 when
// one fails, 77 (ctest's skip) when Chromium or playwright-core is not installed.
import { execFileSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

import { videoChecks } from './BrowserVideoChecks.mjs';
import { readPng } from './png.mjs';
import { startServer } from './ServerLauncher.mjs';

const SKIP = 77;
const [serverPath, webRoot] = process.argv.slice(2);
const chromiumPath = process.env.SLABCAST_CHROMIUM || '/usr/bin/chromium';
if (!serverPath || !webRoot) {
  console.error('usage: node BrowserClientTest.mjs SERVER_PATH WEB_ROOT');
  process.exit(2);
}
if (!existsSync(chromiumPath)) {
  console.log(`SKIP: no Chromium at ${chromiumPath} (apt-get install chromium)`);
  process.exit(SKIP);
}
// The test's setup: playwright-core from package-lock.json, installed once into tests/e2e/node_modules.
const here = dirname(fileURLToPath(import.meta.url));
if (!existsSync(join(here, 'node_modules', 'playwright-core'))) {
  try {
    execFileSync('npm', ['ci', '--no-audit', '--no-fund'], { cwd: here, stdio: 'inherit', timeout: 90000 });
  } catch (e) {
    console.log(`SKIP: npm ci in ${here} failed (${e.message}): playwright-core is not installed`);
    process.exit(SKIP);
  }
}
let chromium;
try {
  ({ chromium } = await import('playwright-core'));
} catch {
  console.log('SKIP: playwright-core is not installed (npm ci in tests/e2e)');
  process.exit(SKIP);
}

const TOKEN = 'browser-e2e';
// A thick slab and a wide parallax, so that the eyes differ clearly.
const VIEW = JSON.stringify({ slab: { thickness_mm: 40 }, stereo: { parallax_deg: 4 } });
let passed = 0;
let failed = 0;
function check(condition, what) {
  if (condition) {
    passed++;
    console.log(`ok   ${what}`);
  } else {
    failed++;
    console.log(`FAIL ${what}`);
  }
}

const server = await startServer(serverPath, ['--volume', 'phantom:64x64x16', '--backend', 'reference',
  '--web-root', webRoot, '--token', TOKEN]);
let browser;
let page;
let defaultServer = null;
try {
  // launch() gives Chromium a new empty profile of its own (a fresh --user-data-dir).
  browser = await chromium.launch({
    executablePath: chromiumPath,
    headless: true,
    timeout: 60000,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--force-color-profile=srgb'],
  });
  page = await browser.newPage({ viewport: { width: 640, height: 480 }, deviceScaleFactor: 1, hasTouch: true });
  page.setDefaultTimeout(30000);
  const consoleErrors = [];
  page.on('console', (m) => m.type() === 'error' && consoleErrors.push(m.text()));
  page.on('pageerror', (e) => consoleErrors.push(String(e)));

  await page.goto(`http://127.0.0.1:${server.port}/?stereo=left&size=96&view=${encodeURIComponent(VIEW)}#token=${TOKEN}`);
  // A final pair of the last command sent, on the canvas.
  const settled = () =>
    page.waitForFunction(() => {
      const s = window.slabcast;
      return s && s.shown && s.shown.final && s.shown.seq === s.lastSentSeq && s.compositions > 0;
    });
  await page.waitForFunction(() => window.slabcast?.state === 'streaming');
  await settled();
  check(true, 'the page loads, connects and shows a final pair');
  const stateText = await page.textContent('#state');
  check(stateText.includes('streaming'), `the connection state is visible ("${stateText}")`);
  const presetButtons = await page.locator('#presets button').count();
  check(presetButtons >= 5, `preset buttons from hello (${presetButtons})`);
  check(!page.url().includes(TOKEN), `the token is taken out of the address (${page.url()})`);

  const box = await page.locator('#view').boundingBox();
  const shot = async () => {
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    return readPng(await page.screenshot({ clip: box }));
  };
  const setStereo = async (mode) => {
    await page.selectOption('#stereo', mode);
    await page.waitForFunction((m) => window.slabcast.stereo === m, mode);
  };
  const px = (img, x, y, c) => img.data[(y * img.width + x) * img.channels + c];
  const maxDiff = (a, ca, b, cb, rows = () => true) => {
    let worst = 0;
    for (let y = 0; y < a.height; y++) {
      if (!rows(y)) continue;
      for (let x = 0; x < a.width; x++) worst = Math.max(worst, Math.abs(px(a, x, y, ca) - px(b, x, y, cb)));
    }
    return worst;
  };
  const brightPixels = (img) => {
    let n = 0;
    for (let i = 0; i < img.width * img.height; i++) if (img.data[i * img.channels] > 20) n++;
    return n;
  };

  const left = await shot();
  await setStereo('right');
  const right = await shot();
  check(brightPixels(left) > 100, `the left eye shows the phantom (${brightPixels(left)} bright pixels)`);
  const eyesDiffer = maxDiff(left, 0, right, 0);
  check(eyesDiffer > 30, `the eyes differ (parallax): max difference ${eyesDiffer}`);

  // jpeg_ls finals (what a slow link gets, here asked for): the vendored CharLS decoder shows the very
  // pixels zstd_delta's final showed of the same view.
  const ls = await browser.newPage({ viewport: { width: 640, height: 480 }, deviceScaleFactor: 1 });
  ls.on('pageerror', (e) => consoleErrors.push(String(e)));
  await ls.goto(`http://127.0.0.1:${server.port}/?stereo=left&size=96&encoding=jpeg_ls&view=${encodeURIComponent(VIEW)}#token=${TOKEN}`);
  await ls.waitForFunction(() => {
    const s = window.slabcast;
    return s && s.shown && s.shown.final && s.compositions > 0;
  });
  const lsEncoding = await ls.evaluate(() => window.slabcast.shown.encoding);
  await ls.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const lsLeft = readPng(await ls.screenshot({ clip: box }));
  const lsDiff = maxDiff(lsLeft, 0, left, 0);
  check(lsEncoding === 'jpeg_ls' && lsDiff === 0, `a jpeg_ls final decodes to zstd_delta's pixels (${lsEncoding}, max difference ${lsDiff})`);
  await ls.close();

  await setStereo('anaglyph');
  const anaglyph = await shot();
  const redVsLeft = maxDiff(anaglyph, 0, left, 0);
  const greenVsRight = maxDiff(anaglyph, 1, right, 1);
  const blueVsRight = maxDiff(anaglyph, 2, right, 2);
  check(redVsLeft <= 2, `anaglyph: red is the left eye (max difference ${redVsLeft})`);
  check(greenVsRight <= 2 && blueVsRight <= 2, `anaglyph: green and blue are the right eye (${greenVsRight}, ${blueVsRight})`);
  check(maxDiff(anaglyph, 0, anaglyph, 1) > 30, 'anaglyph: red and green differ somewhere');

  await setStereo('row-interlaced');
  const interlaced = await shot();
  const evenVsLeft = maxDiff(interlaced, 0, left, 0, (y) => y % 2 === 0);
  const oddVsRight = maxDiff(interlaced, 0, right, 0, (y) => y % 2 === 1);
  check(evenVsLeft <= 2 && oddVsRight <= 2, `row-interlaced: even rows left, odd rows right (${evenVsLeft}, ${oddVsRight})`);

  await page.keyboard.press('e'); // swap eyes
  await page.waitForFunction(() => window.slabcast.swap === true);
  const swapped = await shot();
  const swappedEven = maxDiff(swapped, 0, right, 0, (y) => y % 2 === 0);
  check(swappedEven <= 2, `eye swap: even rows show the right eye (${swappedEven})`);
  await page.keyboard.press('e');

  await setStereo('side-by-side');
  const sbs = await shot();
  const half = Math.floor(sbs.width / 2);
  let leftHalf = 0;
  let rightHalf = 0;
  for (let y = 0; y < sbs.height; y++) {
    for (let x = 0; x < sbs.width; x++) {
      if (px(sbs, x, y, 0) > 20) x < half ? leftHalf++ : rightHalf++;
    }
  }
  check(leftHalf > 50 && rightHalf > 50, `side-by-side: both halves show an eye (${leftHalf}, ${rightHalf})`);
  check(maxDiff(sbs, 0, left, 0) > 30, 'side-by-side differs from the left-only composition');

  // A drag changes the window: the view's width and level, and the pixels.
  await setStereo('left');
  const before = await shot();
  const windowBefore = await page.evaluate(() => window.slabcast.input.host.view().window);
  const seqBefore = await page.evaluate(() => window.slabcast.shown.seq);
  const cx = box.x + box.width / 2;
  const cy = box.y + box.height / 2;
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) await page.mouse.move(cx - 15 * i, cy - 8 * i);
  await page.mouse.up();
  await page.waitForFunction((s) => window.slabcast.lastSentSeq > s, seqBefore);
  await settled();
  const after = await shot();
  const windowAfter = await page.evaluate(() => window.slabcast.input.host.view().window);
  check(windowAfter.width < windowBefore.width && windowAfter.level < windowBefore.level,
    `a drag changes window/level (${windowBefore.width}/${windowBefore.level} -> ${windowAfter.width.toFixed(0)}/${windowAfter.level.toFixed(0)})`);
  const dragDiff = maxDiff(before, 0, after, 0);
  check(dragDiff > 20, `the pair changes after the drag (max difference ${dragDiff})`);

  // The wheel moves the slab.
  const slabBefore = await page.evaluate(() => window.slabcast.input.host.view().slab.center_mm);
  await page.mouse.move(cx, cy);
  await page.mouse.wheel(0, 300);
  await page.waitForFunction((c) => window.slabcast.input.host.view().slab.center_mm !== c, slabBefore);
  await settled();
  check(true, 'the wheel moves the slab and a final pair follows');

  // Touch, as a tablet sends it (CDP touch events): a two-finger pinch zooms in, one finger drags
  // window/level.
  const cdp = await page.context().newCDPSession(page);
  const touch = (type, points) => cdp.send('Input.dispatchTouchEvent', { type, touchPoints: points.map(([x0, y0]) => ({ x: x0, y: y0 })) });
  const zoomBefore = await page.evaluate(() => window.slabcast.input.host.view().zoom);
  await touch('touchStart', [[cx - 20, cy], [cx + 20, cy]]);
  for (let i = 1; i <= 5; i++) await touch('touchMove', [[cx - 20 - 10 * i, cy], [cx + 20 + 10 * i, cy]]);
  await touch('touchEnd', []);
  await page.waitForFunction((z) => window.slabcast.input.host.view().zoom > z, zoomBefore);
  const zoomAfter = await page.evaluate(() => window.slabcast.input.host.view().zoom);
  check(zoomAfter > 1.5 * zoomBefore, `a pinch zooms in (${zoomBefore} -> ${zoomAfter.toFixed(2)})`);
  const widthBefore = await page.evaluate(() => window.slabcast.input.host.view().window.width);
  await touch('touchStart', [[cx, cy]]);
  for (let i = 1; i <= 5; i++) await touch('touchMove', [[cx + 12 * i, cy]]);
  await touch('touchEnd', []);
  await page.waitForFunction((w) => window.slabcast.input.host.view().window.width > w, widthBefore);
  await settled();
  check(true, 'a one-finger drag widens the window and a final pair follows');

  const readout = await page.textContent('#readout');
  check(/pairs\/s/.test(readout) && /latency \d+ ms/.test(readout), `fps and latency readout ("${readout.slice(0, 60)}...")`);
  // The link readout: the server's congestion-control measurements from the stats reply the page
  // asks for once a second, and the bytes a pair this page received.
  await page.waitForFunction(() => window.slabcast.link !== null, null, { timeout: 5000 });
  const linkReadout = await page.textContent('#readout');
  check(/link (not measured yet|[\d.]+ [kM]bit\/s, queue \d+ ms)/.test(linkReadout) && /received \d+ kB a pair/.test(linkReadout),
    `the readout shows the link and the bytes a pair ("${linkReadout.slice(linkReadout.indexOf('link'))}")`);
  // Loopback is never the bottleneck: a small pair waiting out the page's delayed ACK once made the
  // server fit its interactive JPEG quality to a 400 kbit/s "link".
  check(!/link-limited/.test(linkReadout), 'on loopback the link limits nothing');
  check(consoleErrors.length === 0, `no errors in the page's console (${consoleErrors.join(' | ')})`);

  // The first picture, with nothing but the token, of the built-in default volume (the full-size
  // phantom, as the quick start serves it): the default view is a thick slab whose two eyes differ (a
  // depth cue), and the readout says how long it took.
  defaultServer = await startServer(serverPath, ['--volume', 'phantom', '--backend', 'cpu', '--web-root', webRoot,
    '--token', TOKEN]);
  const first = await browser.newPage({ viewport: { width: 640, height: 480 }, deviceScaleFactor: 1 });
  await first.goto(`http://127.0.0.1:${defaultServer.port}/?stereo=left#token=${TOKEN}`);
  await first.waitForFunction(() => window.slabcast?.shown?.final && window.slabcast.compositions > 0);
  const firstBox = await first.locator('#view').boundingBox();
  const firstShot = async () => {
    await first.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    return readPng(await first.screenshot({ clip: firstBox }));
  };
  const firstLeft = await firstShot();
  await first.selectOption('#stereo', 'right');
  await first.waitForFunction(() => window.slabcast.stereo === 'right');
  const firstRight = await firstShot();
  const firstDiffer = maxDiff(firstLeft, 0, firstRight, 0);
  check(firstDiffer > 20, `the first picture's eyes differ with the default view (max difference ${firstDiffer})`);
  await first.selectOption('#stereo', 'anaglyph');
  await first.waitForFunction(() => window.slabcast.stereo === 'anaglyph');
  const firstAnaglyph = await firstShot();
  check(maxDiff(firstAnaglyph, 0, firstAnaglyph, 1) > 20, 'the first anaglyph is not grey: red and cyan differ');
  const firstView = await first.evaluate(() => window.slabcast.input.host.view());
  check(firstView.slab.thickness_mm >= 10 && firstView.mode === 'mip',
    `the default view is a thick MIP slab (${firstView.slab.thickness_mm} mm, ${firstView.mode})`);
  const firstReadout = await first.textContent('#readout');
  const firstMs = /first pair (\d+) ms/.exec(firstReadout);
  check(firstMs !== null, `the readout shows the time to the first pair ("${firstMs ? firstMs[0] : firstReadout}")`);
  if (firstMs) console.log(`first pair: ${firstMs[1]} ms from the connection's open`);
  await first.close();

  await videoChecks(browser, (query) => `http://127.0.0.1:${server.port}/?${query}&stereo=left&size=96&view=${encodeURIComponent(VIEW)}#token=${TOKEN}`, check);

  // A page without a token, on a server that wants one: the token form appears.
  const noToken = await browser.newPage();
  await noToken.goto(`http://127.0.0.1:${server.port}/`);
  await noToken.waitForSelector('#token-form:not([hidden])');
  await noToken.fill('#token-input', TOKEN);
  await noToken.click('#token-form button');
  await noToken.waitForFunction(() => window.slabcast?.state === 'streaming');
  check(true, 'a token entered in the form connects the page');
  await noToken.close();

  // A wrong token: the state says so.
  const refused = await browser.newPage();
  await refused.goto(`http://127.0.0.1:${server.port}/#token=wrong`);
  // The page retries with back-off, so the state moves on: take the text while it says "disconnected".
  const refusedHandle = await refused.waitForFunction(() => {
    const text = document.querySelector('#state')?.textContent || '';
    return text.startsWith('disconnected') ? text : null;
  });
  const refusedText = await refusedHandle.jsonValue();
  check(/refused/.test(refusedText) && /token/.test(refusedText), `a wrong token is reported ("${refusedText}")`);
} catch (e) {
  failed++;
  console.log(`FAIL ${e.stack || e}`);
  if (page) {
    const state = await page.evaluate(() => JSON.stringify({ ...window.slabcast, input: undefined })).catch(() => '?');
    console.log(`page state: ${state}`);
  }
  console.log(server.stderr().slice(-2000));
} finally {
  if (browser) await browser.close();
  await server.stop();
  if (defaultServer) await defaultServer.stop();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
