// The readout's link part: what the server's congestion control measured for this session (the
// stats reply's `link`, asked for once a second) and what this page received, so that a reader on a
// slow link sees why the pictures are smaller or coarser than on the reading-room network.

// Bytes of pair frames received, over the last second.
export class ReceivedBytes {
  constructor() {
    this.samples = []; // [time ms, bytes]
  }

  add(now, bytes) {
    this.samples.push([now, bytes]);
    this.trim(now);
  }

  trim(now) {
    while (this.samples.length && now - this.samples[0][0] > 1000) this.samples.shift();
  }

  // Mean bytes a pair and bits a second over the last second; null without pairs.
  summary(now) {
    this.trim(now);
    if (!this.samples.length) return null;
    const total = this.samples.reduce((sum, [, b]) => sum + b, 0);
    return { bytesPerPair: total / this.samples.length, bitsPerSecond: total * 8 };
  }
}

function megabits(bitsPerSecond) {
  return bitsPerSecond >= 1e6 ? `${(bitsPerSecond / 1e6).toFixed(1)} Mbit/s` : `${(bitsPerSecond / 1e3).toFixed(0)} kbit/s`;
}

// "link 4.8 Mbit/s, queue 12 ms, rtt 41 ms, interactive jpeg q60 (link-limited)  |  received 148 kB a
// pair, 3.1 Mbit/s"; the parts not known yet are left out. `sessionJpegQuality`: the quality the
// session asked for (a lower interactive one was the link's choice).
export function linkText(link, received, sessionJpegQuality) {
  const parts = [];
  if (link) {
    if (link.rate_bytes_per_s > 0) {
      parts.push(`link ${megabits(link.rate_bytes_per_s * 8)}, queue ${Number(link.queue_delay_ms).toFixed(0)} ms`);
    } else {
      parts.push('link not measured yet');
    }
    if (link.rtt_ms > 0) parts.push(`rtt ${Number(link.rtt_ms).toFixed(link.rtt_ms < 10 ? 1 : 0)} ms`);
    const q = link.interactive_jpeg_quality;
    if (q !== null && q !== undefined) {
      parts.push(`interactive jpeg q${q}${sessionJpegQuality && q < sessionJpegQuality ? ' (link-limited)' : ''}`);
    }
    // jpeg_ls: the slow link's lossless encoding (settings slow_link_encoding) chosen for finals.
    if (link.final_encoding === 'jpeg_ls') parts.push('finals jpeg_ls (slow link)');
  }
  const text = parts.join(', ');
  if (!received) return text;
  const got = `received ${(received.bytesPerPair / 1000).toFixed(0)} kB a pair, ${megabits(received.bitsPerSecond)}`;
  return text ? `${text}  |  ${got}` : got;
}
