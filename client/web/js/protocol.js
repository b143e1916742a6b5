// The slabcast protocol as the browser sees it, driven by proto/messages.json (served at
// /proto/messages.json): the pair header's field table, the encodings, the view fields' ranges.
// Nothing here repeats a number that file defines.

let definition = null;

/** Loads messages.json once; every other function needs it. */
export async function loadDefinition(url = 'proto/messages.json') {
  if (definition) return definition;
  const response = await fetch(url, { cache: 'no-store' });
  if (!response.ok) throw new Error(`cannot load the protocol definition ${url}: HTTP ${response.status}`);
  definition = await response.json();
  return definition;
}

export function protocolDefinition() {
  if (!definition) throw new Error('loadDefinition() first');
  return definition;
}

const READERS = {
  u8: (v, o) => v.getUint8(o),
  u16: (v, o) => v.getUint16(o, true),
  u32: (v, o) => v.getUint32(o, true),
  bytes4: (v, o) => String.fromCharCode(v.getUint8(o), v.getUint8(o + 1), v.getUint8(o + 2), v.getUint8(o + 3)),
};
const SIZES = { u8: 1, u16: 2, u32: 4, bytes4: 4 };

function camel(name) {
  return name.replace(/_([a-z])/g, (_, c) => c.toUpperCase());
}

/**
 * Parses one binary pair message: the header (fields named in camelCase, e.g. frameId, leftBytes),
 * the encoding's name, and the two payloads as Uint8Array views. Throws with a sentence naming what is
 * wrong. A longer header of a later version is accepted (fields are only appended).
 */
export function parsePairFrame(buffer) {
  const frame = protocolDefinition().frame;
  const bytes = new Uint8Array(buffer);
  const view = new DataView(buffer);
  const minimum = frame.header_bytes;
  if (bytes.length < minimum) throw new Error(`pair frame of ${bytes.length} bytes is shorter than its ${minimum}-byte header`);
  const header = {};
  for (const f of frame.fields) {
    if (f.offset + SIZES[f.type] > bytes.length) throw new Error(`pair header field ${f.name} lies past the message`);
    header[camel(f.name)] = READERS[f.type](view, f.offset);
  }
  if (header.magic !== frame.magic) throw new Error(`pair frame starts with "${header.magic}", not ${frame.magic}`);
  if (header.headerBytes < minimum) throw new Error(`pair header says ${header.headerBytes} bytes; version ${frame.version} has ${minimum}`);
  if (header.bits !== 8 && header.bits !== 16) throw new Error(`pair bits must be 8 or 16, got ${header.bits}`);
  const encoding = protocolDefinition().encodings.find((e) => e.id === header.encoding);
  if (!encoding) throw new Error(`pair encoding ${header.encoding} is not one this client knows`);
  const end = header.headerBytes + header.leftBytes + header.rightBytes;
  if (end !== bytes.length) throw new Error(`pair payload sizes add up to ${end} bytes, the message has ${bytes.length}`);
  const flags = frame.flags;
  return {
    header,
    encoding: encoding.name,
    final: (header.flags & flags.final) !== 0,
    mono: (header.flags & flags.mono) !== 0,
    left: bytes.subarray(header.headerBytes, header.headerBytes + header.leftBytes),
    right: bytes.subarray(header.headerBytes + header.leftBytes, end),
  };
}

/** The spec of a dotted view field ("window.level"), or null. */
export function viewField(path) {
  let node = protocolDefinition().view;
  const parts = path.split('.');
  for (let i = 0; i < parts.length; i++) {
    node = i === 0 ? node[parts[i]] : node.fields?.[parts[i]];
    if (!node) return null;
  }
  return node;
}

/** Clamps a number to a view field's documented range. */
export function clampField(path, value) {
  const spec = viewField(path);
  if (!spec || typeof value !== 'number' || Number.isNaN(value)) return value;
  return Math.min(spec.max, Math.max(spec.min, value));
}

export function endpoint() {
  return protocolDefinition().endpoint;
}
