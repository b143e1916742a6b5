// The browser client's h264 stream (PROTOCOL.md "The h264 stream"), run by BrowserClientTest: a page
// asked for video (?video=1) on http://127.0.0.1 (a secure context) decodes it with WebCodecs'
// VideoDecoder during a drag, every frame without an error, and says so in its readout; a page whose
// browser has no VideoDecoder falls back to jpeg and says why.

// Drags across the page's canvas (each step a view command, so the pairs are interactive) and waits
// for the final pair of the last command.
async function drag(page) {
  const box = await page.locator('#view').boundingBox();
  const cx = box.x + box.width / 2;
  const cy = box.y + box.height / 2;
  const seqBefore = await page.evaluate(() => window.slabcast.lastSentSeq);
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  for (let i = 1; i <= 20; i++) await page.mouse.move(cx - 8 * i, cy - 4 * i);
  await page.mouse.up();
  await page.waitForFunction((s) => window.slabcast.lastSentSeq > s, seqBefore);
  await page.waitForFunction(() => {
    const s = window.slabcast;
    return s.shown && s.shown.final && s.shown.seq === s.lastSentSeq;
  });
}

function videoState(page) {
  return page.evaluate(() => {
    const v = window.slabcast.video;
    return { on: v.on, why: v.why, frames: v.stream.frames, errors: v.stream.errors, readout: document.querySelector('#readout').textContent };
  });
}

export async function videoChecks(browser, url, check) {
  const page = await browser.newPage({ viewport: { width: 640, height: 480 } });
  await page.goto(url('video=1'));
  await page.waitForFunction(() => window.slabcast?.state === 'streaming');
  const asked = await videoState(page);
  check(asked.on, `?video=1: VideoDecoder decodes h264 here (${asked.why})`);
  await drag(page);
  const streamed = await videoState(page);
  check(streamed.frames >= 1 && streamed.errors === 0,
    `a drag's interactive pairs come as h264 and decode (${streamed.frames} frames, ${streamed.errors} errors)`);
  check(streamed.readout.includes('video h264'), `the readout says so ("${streamed.readout.match(/video[^|]*/)?.[0]}")`);
  const shown = await page.evaluate(() => window.slabcast.shown.encoding);
  check(shown === 'zstd_delta', `the final pair stays lossless (${shown})`);
  await page.close();

  // A browser without WebCodecs (as over plain http from another host): jpeg, and the readout says why.
  const bare = await browser.newPage({ viewport: { width: 640, height: 480 } });
  await bare.addInitScript(() => {
    delete window.VideoDecoder;
  });
  await bare.goto(url('video=1'));
  await bare.waitForFunction(() => window.slabcast?.state === 'streaming');
  await drag(bare);
  const fallback = await videoState(bare);
  check(!fallback.on && fallback.frames === 0 && /no VideoDecoder/.test(fallback.why),
    `without VideoDecoder the page asks for jpeg (${fallback.why})`);
  check(fallback.readout.includes('video off'), `and its readout says why ("${fallback.readout.match(/video[^|]*/)?.[0]}")`);
  await bare.close();
}
