// The h264 stream in the browser (PROTOCOL.md "The h264 stream"): WebCodecs' VideoDecoder with
// optimizeForLatency, one per connection. Each frame is the pair side by side (a mono pair: one eye),
// display values as full-range luma; the eyes are read from the decoded picture's luma plane
// (VideoFrame.copyTo), so no colour conversion touches them. Frames must be decoded in the order they
// came, every one of them: a frame needs the ones before it back to the last keyframe.

// High profile, level 4.2: what x264 writes for up to 2 x 1024 x 1024 at 30 frames a second.
export const H264_CODEC = 'avc1.64002a';

/**
 * Whether this page can decode the stream: {ok: true} or {ok: false, why}. VideoDecoder exists only
 * in a secure context (https, or http from 127.0.0.1 / localhost).
 */
export async function videoSupport(width = 1024, height = 512) {
  if (typeof VideoDecoder === 'undefined') {
    return { ok: false, why: 'this browser has no VideoDecoder (WebCodecs needs a secure context: https or localhost)' };
  }
  try {
    const r = await VideoDecoder.isConfigSupported({ codec: H264_CODEC, codedWidth: width, codedHeight: height, optimizeForLatency: true });
    return r.supported ? { ok: true } : { ok: false, why: `VideoDecoder does not support ${H264_CODEC} at ${width}x${height}` };
  } catch (e) {
    return { ok: false, why: `VideoDecoder.isConfigSupported failed: ${e.message}` };
  }
}

/** One connection's stream: decode(frame) resolves to [left, right] grey arrays, in order. */
export class VideoStream {
  constructor() {
    this.decoder = null;
    this.waiting = []; // resolvers of the frames sent to the decoder, oldest first
    this.synced = false; // from a keyframe until an error
    this.frames = 0;
    this.errors = 0;
  }

  reset() {
    if (this.decoder && this.decoder.state !== 'closed') this.decoder.close();
    this.decoder = null;
    for (const w of this.waiting) w.reject(new Error('the stream was reset'));
    this.waiting = [];
    this.synced = false;
  }

  open() {
    this.decoder = new VideoDecoder({
      output: (picture) => this.output(picture),
      error: (e) => this.fail(e),
    });
    this.decoder.configure({ codec: H264_CODEC, optimizeForLatency: true });
  }

  fail(e) {
    this.errors += 1;
    this.synced = false;
    for (const w of this.waiting) w.reject(e instanceof Error ? e : new Error(String(e)));
    this.waiting = [];
    this.decoder = null; // a decoder that failed is closed: the next keyframe opens another
  }

  async output(picture) {
    const w = this.waiting.shift();
    try {
      if (!w) return;
      const layout = [];
      const buffer = new Uint8Array(picture.allocationSize());
      const planes = await picture.copyTo(buffer);
      layout.push(...planes);
      const { offset, stride } = layout[0]; // luma, in I420 and NV12 alike
      const eyes = [];
      for (let eye = 0; eye < 2; eye++) {
        const grey = new Uint8ClampedArray(w.width * w.height);
        const x0 = w.mono ? 0 : eye * w.width;
        for (let y = 0; y < w.height; y++) {
          const row = offset + y * stride + x0;
          grey.set(buffer.subarray(row, row + w.width), y * w.width);
        }
        eyes.push(grey);
      }
      this.frames += 1;
      w.resolve(eyes);
    } catch (e) {
      w?.reject(e);
    } finally {
      picture.close();
    }
  }

  /** Resolves to [left, right]; rejects when the frame cannot be decoded (ask for a keyframe then). */
  decode(frame) {
    const h = frame.header;
    const key = (h.flags & 8) !== 0;
    if (!key && !this.synced) {
      const e = new Error('a P-frame with no keyframe before it');
      e.waiting = true; // not the decoder's failure: the stream waits for a keyframe
      return Promise.reject(e);
    }
    if (key && !this.decoder) this.open();
    this.synced = true;
    return new Promise((resolve, reject) => {
      this.waiting.push({ resolve, reject, width: h.width, height: h.height, mono: (h.flags & 2) !== 0 });
      try {
        this.decoder.decode(new EncodedVideoChunk({ type: key ? 'key' : 'delta', timestamp: h.frame_id * 1000, data: frame.left }));
      } catch (e) {
        this.fail(e);
      }
    });
  }
}

// How many frames in a row may fail before the page gives the stream up and asks for jpeg.
const FAILURES_BEFORE_JPEG = 3;
const KEYFRAME_INTERVAL_MS = 500; // messages.json client keyframe.keyframe_interval_ms

/**
 * The page's side of the stream: whether it is asked for (?interactive_encoding=h264 or ?video=1),
 * whether this browser and the server can do it (else jpeg, and the readout says why), each h264
 * frame through the connection's VideoStream in order, a keyframe request after a frame that did not
 * decode, and jpeg after FAILURES_BEFORE_JPEG of them in a row.
 */
export class VideoControl {
  constructor(wanted) {
    this.wanted = wanted;
    this.on = false;
    this.why = wanted ? 'not checked yet' : 'not asked for (?video=1)';
    this.stream = new VideoStream();
    this.failures = 0;
    this.lastRequest = -Infinity;
  }

  /** Before connecting: the settings to ask for (interactive_encoding h264, or jpeg with a reason). */
  async settings(settings) {
    if (!this.wanted) return settings;
    const support = await videoSupport();
    this.on = support.ok;
    this.why = support.ok ? 'WebCodecs VideoDecoder' : support.why;
    const out = { ...settings, interactive_encoding: support.ok ? 'h264' : 'jpeg' };
    return out;
  }

  /** At hello (before the settings are sent): a server that does not offer h264 gets jpeg asked. */
  onHello(hello, connection) {
    if (!this.on) return;
    if (!(hello.encodings || []).includes('h264')) {
      this.off(connection, 'the server does not offer h264');
    }
  }

  off(connection, why) {
    this.on = false;
    this.why = why;
    if (connection.settings) connection.settings.interactive_encoding = 'jpeg';
    connection.send({ type: 'settings', interactive_encoding: 'jpeg' });
  }

  /** Resolves to [left, right] of an h264 frame; a failure asks for a keyframe (or gives up). */
  decode(frame, connection) {
    return this.stream.decode(frame).then(
      (eyes) => {
        this.failures = 0;
        return eyes;
      },
      (e) => {
        if (!e.waiting) this.failures += 1;
        if (this.failures >= FAILURES_BEFORE_JPEG) {
          this.off(connection, `the decoder failed ${this.failures} times: ${e.message}`);
        } else if (performance.now() - this.lastRequest >= KEYFRAME_INTERVAL_MS) {
          this.lastRequest = performance.now();
          connection.send({ type: 'keyframe' });
        }
        throw e;
      },
    );
  }

  text() {
    if (!this.wanted) return '';
    return `  |  video ${this.on ? 'h264' : 'off'} (${this.why}; ${this.stream.frames} frames, ${this.stream.errors} errors)`;
  }
}
