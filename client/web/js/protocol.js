// The slabcast protocol as the browser client uses it: proto/js (served at /proto/js/, with
// proto/messages.json beside it) checks views and decodes pair frames, driven by messages.json, the
// same definition and conformance vectors as the C++ codec; this module adapts it to the client.

import { loadProtocol } from '../proto/js/slabcast-proto.mjs';

let protocol = null;

/** Loads proto/js and messages.json once; every other function needs it. */
export async function loadDefinition() {
  if (!protocol) protocol = await loadProtocol();
  return protocol.definition;
}

export function protocolDefinition() {
  if (!protocol) throw new Error('loadDefinition() first');
  return protocol.definition;
}

/**
 * Parses one binary pair message: the header (seq, frameId, width, height, bits, ...), the
 * encoding's name, and the two payloads as Uint8Array views. Throws with proto/js's sentence naming
 * what is wrong.
 */
export function parsePairFrame(buffer) {
  const r = protocol.decodeFrame(buffer);
  if (!r.ok) throw new Error(r.message);
  const h = r.header;
  return {
    header: { ...h, frameId: h.frame_id, headerBytes: h.header_bytes, leftBytes: h.left_bytes, rightBytes: h.right_bytes },
    encoding: h.encoding_name,
    final: h.final,
    mono: h.mono,
    left: r.left,
    right: r.right,
  };
}

/** A partial view applied to a full one, checked field by field: {ok, view} or {ok: false, code, message}. */
export function applyViewPatch(view, patch) {
  return protocol.applyViewPatch(view, patch);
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

/**
 * The partial view a preset of hello stands for: its window, and its mode and slab thickness where
 * it sets them (proto/js's, as the C++ proto::presetViewPatch: server, viewer and page agree).
 */
export function presetViewPatch(preset) {
  return protocol.presetViewPatch(preset);
}
