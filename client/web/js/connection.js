// The websocket session with slabcast-server: connects to /stream?volume=ID with subprotocol
// slabcast (token and volume from the page's ?token= and ?volume=), answers hello with open (the whole current view, so a reconnection
// restores it), keeps the view and the command seq, and reconnects with back-off. Emits events:
//   state  {state: 'connecting'|'open'|'disconnected'|'failed', message}
//   hello  {hello}        opened {volume, view}
//   pair   {frame, latencyMs, bytes}  (frame from parsePairFrame; bytes: the whole message's)
//   stats  the server's stats reply
//   error  {code, message, seq}

import { applyViewPatch, endpoint, parsePairFrame, presetViewPatch, protocolDefinition } from './protocol.js';

// The reconnection's back-off, messages.json's endpoint (as the C++ clients' proto::ReconnectBackoff).
const firstBackoffMs = () => endpoint().reconnect_first_ms;
const maxBackoffMs = () => endpoint().reconnect_max_ms;
const MAX_TRACKED_SEQS = 512;

function isObject(v) {
  return v !== null && typeof v === 'object' && !Array.isArray(v);
}

/** Deep merge of a partial view into a full one (objects merge, arrays and values replace). */
export function mergeView(target, patch) {
  const out = { ...target };
  for (const [k, v] of Object.entries(patch)) out[k] = isObject(v) && isObject(out[k]) ? mergeView(out[k], v) : v;
  return out;
}

export class SlabcastConnection extends EventTarget {
  constructor({ token = '', volume = '', settings = null, location = window.location } = {}) {
    super();
    this.token = token;
    this.volumeWanted = volume;
    this.settings = settings;
    this.location = location;
    this.socket = null;
    this.seq = 0;
    this.sentAt = new Map();
    this.view = null; // the full view once opened
    this.hello = null;
    this.volume = null; // the open volume's catalogue entry
    this.opened = false;
    this.backoffMs = firstBackoffMs();
    this.everOpened = false;
    this.fatal = null;
  }

  /** A new token (the page's form): the next connection presents it, at once. */
  setToken(token) {
    this.token = token;
    this.fatal = null;
    clearTimeout(this.retryTimer);
    this.backoffMs = firstBackoffMs();
    if (this.socket) this.socket.close();
    else this.connect();
  }

  /** The subprotocols offered: slabcast, and the token as slabcast.token.T (browsers can set no header). */
  subprotocols() {
    const e = endpoint();
    return this.token ? [e.subprotocol, `${e.token_subprotocol_prefix}${this.token}`] : [e.subprotocol];
  }

  /**
   * The stream's address: the volume when known (the page's ?volume=, or after a
   * first open the volume it opened), so that a router in front of several servers can send the
   * session to one that holds that volume before the websocket opens.
   */
  url() {
    const scheme = this.location.protocol === 'https:' ? 'wss:' : 'ws:';
    const e = endpoint();
    const params = new URLSearchParams();
    const volume = this.volumeWanted || this.volume?.id;
    if (volume) params.set(e.volume_query_parameter, volume);
    const query = params.toString();
    return `${scheme}//${this.location.host}${e.path}${query ? `?${query}` : ''}`;
  }

  emit(type, detail) {
    this.dispatchEvent(new CustomEvent(type, { detail }));
  }

  connect() {
    this.emit('state', { state: 'connecting', message: `connecting to ${this.location.host}` });
    let socket;
    try {
      socket = new WebSocket(this.url(), this.subprotocols());
    } catch (e) {
      this.fail(`cannot open a websocket: ${e.message}`);
      return;
    }
    socket.binaryType = 'arraybuffer';
    this.socket = socket;
    let wasOpen = false;
    socket.onopen = () => {
      wasOpen = true;
      this.everOpened = true;
      this.backoffMs = firstBackoffMs();
      this.opened = false;
      this.hello = null;
      this.sentAt.clear();
      this.emit('state', { state: 'open', message: 'connected; waiting for hello' });
    };
    socket.onmessage = (event) => this.onMessage(event.data);
    socket.onclose = (event) => {
      if (this.socket !== socket) return;
      this.socket = null;
      this.opened = false;
      if (this.fatal) return;
      const why = wasOpen
        ? `connection closed (code ${event.code}${event.reason ? ': ' + event.reason : ''})`
        : 'the server refused the connection or is not reachable' +
          (this.token ? ' (is the token right?)' : ' (does it require a token? enter it above, or add #token=... to the page address)');
      const delay = this.backoffMs;
      this.backoffMs = Math.min(this.backoffMs * 2, maxBackoffMs());
      this.emit('state', { state: 'disconnected', message: `${why}; retrying in ${(delay / 1000).toFixed(1)} s` });
      this.retryTimer = setTimeout(() => this.connect(), delay);
    };
  }

  fail(message) {
    this.fatal = message;
    this.emit('state', { state: 'failed', message });
    if (this.socket) this.socket.close();
  }

  send(message) {
    if (this.socket && this.socket.readyState === WebSocket.OPEN) this.socket.send(JSON.stringify(message));
  }

  nextSeq() {
    this.seq += 1;
    this.sentAt.set(this.seq, performance.now());
    if (this.sentAt.size > MAX_TRACKED_SEQS) this.sentAt.delete(this.sentAt.keys().next().value);
    return this.seq;
  }

  onMessage(data) {
    if (typeof data !== 'string') {
      let frame;
      try {
        frame = parsePairFrame(data);
      } catch (e) {
        this.emit('error', { code: 'bad_pair', message: e.message });
        return;
      }
      let latencyMs = null;
      const sent = this.sentAt.get(frame.header.seq);
      if (sent !== undefined) {
        latencyMs = performance.now() - sent;
        for (const k of [...this.sentAt.keys()]) if (k <= frame.header.seq) this.sentAt.delete(k);
      }
      this.emit('pair', { frame, latencyMs, bytes: data.byteLength });
      return;
    }
    let m;
    try {
      m = JSON.parse(data);
    } catch {
      this.emit('error', { code: 'bad_json', message: `the server sent text that is not JSON: ${data.slice(0, 80)}` });
      return;
    }
    switch (m.type) {
      case 'hello':
        this.onHello(m);
        break;
      case 'opened':
        this.opened = true;
        if (m.view) this.view = m.view;
        this.emit('opened', { volume: m.volume, view: this.view });
        break;
      case 'error':
        if (m.code === 'unknown_volume' && !this.opened) this.fail(`the server refused the volume: ${m.message}`);
        this.emit('error', m);
        break;
      case 'stats':
        this.emit('stats', m);
        break;
      default:
        break; // pong, settings, and types of later versions
    }
  }

  onHello(hello) {
    this.hello = hello;
    const def = protocolDefinition();
    if (hello.protocol !== def.protocol || hello.protocol_version !== def.protocol_version) {
      this.fail(
        `the server speaks ${hello.protocol} version ${hello.protocol_version}; this page speaks ` +
          `${def.protocol} version ${def.protocol_version}: reload the page from that server`,
      );
      return;
    }
    const volumes = hello.volumes || [];
    this.volume = this.volumeWanted ? volumes.find((v) => v.id === this.volumeWanted) : volumes[0];
    if (!this.volume) {
      this.fail(
        volumes.length === 0
          ? "the server's catalogue is empty"
          : `volume "${this.volumeWanted}" is not in the server's catalogue (${volumes.map((v) => v.id).join(', ')})`,
      );
      return;
    }
    if (!this.view) this.view = hello.view;
    this.emit('hello', { hello });
    if (this.settings) this.send({ type: 'settings', ...this.settings });
    this.send({ type: 'open', volume: this.volume.id, view: this.view, seq: this.nextSeq() });
  }

  /**
   * Applies a partial view locally (checked by proto/js first: an invalid one is reported, not sent)
   * and sends it; returns its seq (null when not sent).
   */
  sendView(patch, preset = null) {
    if (!this.view) return null;
    let view = this.view;
    if (preset) {
      const p = (this.hello?.presets || []).find((x) => x.name === preset);
      if (p) view = mergeView(view, presetViewPatch(p));
    }
    const checked = applyViewPatch(view, patch);
    if (!checked.ok) {
      this.emit('error', { code: checked.code, message: checked.message });
      return null;
    }
    this.view = checked.view;
    if (!this.opened) return null; // the next open carries the whole view
    const message = { type: 'view', seq: this.nextSeq(), view: patch };
    if (preset) message.preset = preset;
    this.send(message);
    return message.seq;
  }
}
