// The slabcast browser client: wires the connection, the decoder, the compositor and the controls to
// the page. Page parameters: ?volume=ID &stereo=MODE &swap=1 &size=N &encoding=E
// &interactive_encoding=E &view=JSON (a partial view for the first open). The token comes in the
// address' fragment (#token=T), which no server or proxy sees or logs, or from the form the page
// shows when the server asks for one; it is kept for the tab (sessionStorage) and taken out of the
// address, and it travels in the websocket's subprotocol list, never in a URL. window.slabcast exposes the state for tests and the curious.

import { compose, layout, STEREO_MODES } from './compose.js';
import { mergeView, SlabcastConnection } from './connection.js';
import { InputController } from './controls.js';
import { canDecodeJpegLs, decodeEye } from './decode.js';
import { VideoControl } from './video.js';
import { linkText, ReceivedBytes } from './linkReadout.js';
import { loadDefinition } from './protocol.js';

const params = new URLSearchParams(window.location.search);
const TOKEN_KEY = 'slabcast.token';

// The token: #token= (then removed from the address and the history), else this tab's stored one.
function pageToken() {
  const fragment = new URLSearchParams(window.location.hash.slice(1));
  const fromFragment = fragment.get('token');
  if (fromFragment) {
    sessionStorage.setItem(TOKEN_KEY, fromFragment);
    fragment.delete('token');
    const rest = fragment.toString();
    history.replaceState(null, '', window.location.pathname + window.location.search + (rest ? `#${rest}` : ''));
    return fromFragment;
  }
  return sessionStorage.getItem(TOKEN_KEY) || '';
}
const $ = (id) => document.getElementById(id);
const canvas = $('view');
const context = canvas.getContext('2d', { willReadFrequently: true });

const page = {
  state: 'loading',
  stereo: STEREO_MODES.includes(params.get('stereo')) ? params.get('stereo') : 'anaglyph',
  swap: params.get('swap') === '1',
  readout: true,
  shown: null, // header of the pair on the canvas: {seq, frameId, final, encoding, width, height}
  pairsShown: 0,
  pairsSkipped: 0,
  compositions: 0,
  lastSentSeq: 0,
  errors: [],
  latencies: [],
  shownTimes: [],
  connectedAt: null, // performance.now() when the first connection opened
  firstPairMs: null, // from then to the first pair on the canvas
  firstPairArrivedMs: null, // from then to the first pair's arrival (before its decoding)
  link: null, // the last stats reply's link (congestion control's measurements)
  received: new ReceivedBytes(),
};
window.slabcast = page;

let connection = null;
let eyes = null; // {width, height, left: Uint8ClampedArray, right}
let pending = null;
let decoding = false;
let firstHello = true;
// The h264 stream, when the page is asked for it (?video=1 or ?interactive_encoding=h264).
const video = new VideoControl(params.get('video') === '1' || params.get('interactive_encoding') === 'h264');
page.video = video;

function setState(state, message) {
  page.state = state;
  const el = $('state');
  el.textContent = message ? `${state}: ${message}` : state;
  el.className = `state state-${state}`;
}

function showError(message) {
  page.errors.push(message);
  const el = $('error');
  el.textContent = message;
  el.hidden = false;
  clearTimeout(showError.timer);
  showError.timer = setTimeout(() => (el.hidden = true), 8000);
}

function greyToCanvas(grey, width, height) {
  const eye = new OffscreenCanvas(width, height);
  const c = eye.getContext('2d');
  const image = c.createImageData(width, height);
  const d = image.data;
  for (let i = 0, j = 0; i < grey.length; i++, j += 4) {
    d[j] = d[j + 1] = d[j + 2] = grey[i];
    d[j + 3] = 255;
  }
  c.putImageData(image, 0, 0);
  return eye;
}

// Scales one eye to its place on a canvas-sized buffer (nearest neighbour: what the eye sent, no blur
// between rows that interlacing would mix).
function placed(eye, rect, cw, ch) {
  const buffer = new OffscreenCanvas(cw, ch);
  const c = buffer.getContext('2d', { willReadFrequently: true });
  c.fillStyle = '#000';
  c.fillRect(0, 0, cw, ch);
  c.imageSmoothingEnabled = false;
  c.drawImage(eye, rect.x, rect.y, rect.w, rect.h);
  return c.getImageData(0, 0, cw, ch).data;
}

function draw() {
  const dpr = window.devicePixelRatio || 1;
  const cw = Math.max(1, Math.round(canvas.clientWidth * dpr));
  const ch = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width !== cw || canvas.height !== ch) {
    canvas.width = cw;
    canvas.height = ch;
  }
  if (!eyes) {
    context.fillStyle = '#000';
    context.fillRect(0, 0, cw, ch);
    return;
  }
  const first = page.swap ? eyes.rightCanvas : eyes.leftCanvas;
  const second = page.swap ? eyes.leftCanvas : eyes.rightCanvas;
  const rects = layout(page.stereo, cw, ch, eyes.width, eyes.height);
  const L = placed(first, rects.left, cw, ch);
  const R = placed(second, rects.right, cw, ch);
  const out = context.createImageData(cw, ch);
  compose(page.stereo, L, R, out.data, cw, ch);
  context.putImageData(out, 0, 0);
  page.compositions += 1;
  page.displayWidthPx = rects.left.w;
}

async function drain() {
  decoding = true;
  while (pending) {
    const pending0 = pending;
    const { frame, latencyMs } = pending;
    pending = null;
    const h = frame.header;
    try {
      // An h264 frame was given to the stream's decoder when it came (every one, in order).
      const [left, right] = pending0.decoded
        ? await pending0.decoded
        : await Promise.all([
            decodeEye(frame.left, frame.encoding, h.width, h.height, h.bits),
            decodeEye(frame.right, frame.encoding, h.width, h.height, h.bits),
          ]);
      eyes = {
        width: h.width,
        height: h.height,
        leftCanvas: greyToCanvas(left, h.width, h.height),
        rightCanvas: greyToCanvas(right, h.width, h.height),
      };
      draw();
      page.shown = { seq: h.seq, frameId: h.frameId, final: frame.final, encoding: frame.encoding, width: h.width, height: h.height, bits: h.bits, setting: h.setting, errorCounts: h.error_centicounts };
      page.pairsShown += 1;
      const now = performance.now();
      // The time to a first picture: from the connection's open to its pair on the canvas.
      if (page.firstPairMs === null && page.connectedAt !== null) page.firstPairMs = now - page.connectedAt;
      page.shownTimes.push(now);
      while (page.shownTimes.length && now - page.shownTimes[0] > 1000) page.shownTimes.shift();
      if (latencyMs !== null) {
        page.latencies.push(latencyMs);
        if (page.latencies.length > 20) page.latencies.shift();
      }
      updateReadout();
    } catch (e) {
      showError(`could not decode a ${frame.encoding} pair: ${e.message}`);
    }
  }
  decoding = false;
}

function fmt(x, digits = 0) {
  return x === null || x === undefined ? '-' : Number(x).toFixed(digits);
}

// The quality setting that made the shown pair (the frame header's ladder step, hello's
// quality_ladder names it) and its measured mean error against the float64 reference.
function qualityText(s) {
  if (s.setting === undefined) return '';
  if (s.setting === 255) return ' (fixed setting, error not measured)';
  const step = connection?.hello?.quality_ladder?.[s.setting];
  const name = step ? step.setting : `step ${s.setting}`;
  return s.setting === 0 ? ` ${name} (accurate)` : ` ${name} (~${fmt(s.errorCounts / 100, 2)} counts off)`;
}

function updateReadout() {
  const el = $('readout');
  el.hidden = !page.readout;
  const v = connection?.view;
  if (!v) {
    el.textContent = '';
    return;
  }
  const last = page.latencies.at(-1);
  const mean = page.latencies.length ? page.latencies.reduce((a, b) => a + b, 0) / page.latencies.length : null;
  const s = page.shown;
  el.textContent =
    `W/L ${fmt(v.window.width)}/${fmt(v.window.level)}  slab ${fmt(v.slab.center_mm, 1)} mm` +
    `  thickness ${v.slab.thickness_mm === null ? '1 slice' : fmt(v.slab.thickness_mm, 1) + ' mm'}  ${v.mode}` +
    `  parallax ${fmt(v.stereo.parallax_deg, 2)}°  zoom ${fmt(v.zoom, 2)}` +
    `  |  ${page.shownTimes.length} pairs/s  latency ${fmt(last)} ms (mean ${fmt(mean)})` +
    (s ? `  |  ${s.width}x${s.height} ${s.encoding} ${s.final ? 'final' : 'interactive'}${qualityText(s)}` : '') +
    `  |  ${page.stereo}${page.swap ? ' (swapped)' : ''}` +
    (page.firstPairMs !== null ? `  |  first pair ${fmt(page.firstPairMs)} ms` : '') +
    video.text() +
    linkPart();
}

function linkPart() {
  const quality = connection?.settings?.jpeg_quality ?? connection?.hello?.defaults?.jpeg_quality;
  const text = linkText(page.link, page.received.summary(performance.now()), quality);
  return text ? `  |  ${text}` : '';
}

function setStereo(mode) {
  if (!STEREO_MODES.includes(mode)) return;
  page.stereo = mode;
  $('stereo').value = mode;
  draw();
  updateReadout();
}

function toggleSwap() {
  page.swap = !page.swap;
  $('swap').checked = page.swap;
  draw();
  updateReadout();
}

function sendView(patch, preset = null) {
  const seq = connection.sendView(patch, preset);
  if (seq !== null) page.lastSentSeq = seq;
  updateReadout();
  return seq;
}

function reset() {
  const defaults = connection?.hello?.view;
  if (defaults && connection.view) sendView({ ...defaults, image: connection.view.image });
}

function buildPresetButtons(presets) {
  const box = $('presets');
  box.replaceChildren();
  presets.forEach((p, i) => {
    const b = document.createElement('button');
    b.textContent = p.name;
    b.title = `level ${p.level}, width ${p.width}${i < 10 ? ` (key ${(i + 1) % 10})` : ''}`;
    b.dataset.preset = p.name;
    b.addEventListener('click', () => sendView({}, p.name));
    box.append(b);
  });
}

async function start() {
  setState('loading', 'protocol definition');
  try {
    await loadDefinition();
  } catch (e) {
    setState('failed', e.message);
    return;
  }
  let settings = {};
  for (const key of ['encoding', 'interactive_encoding']) if (params.get(key)) settings[key] = params.get(key);
  settings = await video.settings(settings);
  // Finals on a slow link may come as jpeg_ls, smaller than zstd_delta, once its decoder has loaded.
  if (await canDecodeJpegLs()) settings.slow_link_encoding = 'jpeg_ls';
  if (params.has('token')) {
    showError('?token= is ignored: a query string is logged by proxies and servers; give the token as #token=... or in the form');
  }
  connection = new SlabcastConnection({
    token: pageToken(),
    volume: params.get('volume') || '',
    settings: Object.keys(settings).length ? settings : null,
  });
  const size = Number(params.get('size'));
  connection.addEventListener('state', (e) => {
    setState(e.detail.state, e.detail.message);
    if (e.detail.state === 'open' && page.connectedAt === null) page.connectedAt = performance.now();
    if (e.detail.state === 'open') video.stream.reset(); // a new session: a new stream, from its keyframe
    // Refused before it opened: the server may want a token (or another one).
    if (e.detail.state === 'disconnected' && !connection.everOpened) $('token-form').hidden = false;
  });
  $('token-form').addEventListener('submit', (e) => {
    e.preventDefault();
    const token = $('token-input').value.trim();
    $('token-input').value = '';
    $('token-form').hidden = true;
    if (token) sessionStorage.setItem(TOKEN_KEY, token);
    connection.setToken(token);
  });
  connection.addEventListener('hello', (e) => {
    buildPresetButtons(e.detail.hello.presets || []);
    video.onHello(e.detail.hello, connection);
    if (firstHello) {
      firstHello = false; // a reconnection keeps the reader's view
      if (size >= 16 && size <= 4096) connection.view = mergeView(connection.view, { image: { width: size, height: size } });
      if (params.get('view')) {
        try {
          connection.view = mergeView(connection.view, JSON.parse(params.get('view')));
        } catch (err) {
          showError(`?view= is not JSON: ${err.message}`);
        }
      }
    }
    setState('open', `${e.detail.hello.backend || ''} server ${e.detail.hello.server_version || ''}; opening ${connection.volume.id}`);
  });
  connection.addEventListener('opened', (e) => {
    page.lastSentSeq = connection.seq; // the open's seq: its first pair carries it
    setState('streaming', `volume ${e.detail.volume}`);
    updateReadout();
  });
  connection.addEventListener('pair', (e) => {
    if (page.firstPairArrivedMs === null && page.connectedAt !== null) page.firstPairArrivedMs = performance.now() - page.connectedAt;
    page.received.add(performance.now(), e.detail.bytes);
    if (pending) page.pairsSkipped += 1; // newest only: the older one is never shown
    if (e.detail.frame.encoding === 'h264') {
      e.detail.decoded = video.decode(e.detail.frame, connection);
      e.detail.decoded.catch(() => {}); // a skipped frame's failure is the stream's (VideoControl)
    }
    pending = e.detail;
    if (!decoding) drain();
  });
  connection.addEventListener('error', (e) => showError(`${e.detail.code}: ${e.detail.message}`));
  connection.addEventListener('stats', (e) => {
    page.link = e.detail.link || null;
    updateReadout();
  });
  // The link readout: one stats request a second while a volume is open (within the server's
  // command rate; a stats reply costs no render).
  setInterval(() => {
    if (connection.opened) connection.send({ type: 'stats' });
  }, 1000);

  const host = {
    view: () => connection.view,
    volume: () => connection.volume,
    presets: () => connection.hello?.presets || [],
    sendView,
    setStereo,
    toggleSwap,
    toggleReadout: () => {
      page.readout = !page.readout;
      updateReadout();
    },
    reset,
    displayWidthPx: () => page.displayWidthPx || canvas.clientWidth,
  };
  page.input = new InputController(canvas, host);

  $('stereo').value = page.stereo;
  $('stereo').addEventListener('change', (e) => setStereo(e.target.value));
  $('swap').checked = page.swap;
  $('swap').addEventListener('change', () => toggleSwap());
  for (const b of document.querySelectorAll('[data-mode]')) b.addEventListener('click', () => sendView({ mode: b.dataset.mode }));
  $('reset').addEventListener('click', reset);
  new ResizeObserver(() => draw()).observe(canvas);
  connection.connect();
}

start();
