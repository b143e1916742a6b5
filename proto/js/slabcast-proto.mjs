// slabcast's protocol for JavaScript (browser and node): the checks are driven by proto/messages.json,
// exactly as the C++ codec's are, and proto/vectors holds both to the same answers.
//
//   import { createProtocol, loadProtocol } from "./slabcast-proto.mjs";
//   const proto = await loadProtocol();            // fetches ../messages.json next to this file
//   const r = proto.parseClientMessage(text);      // {ok, message, seq} or {ok: false, code, message, seq}
//   const f = proto.decodeFrame(arrayBuffer);      // {ok, header, left, right} or {ok: false, code, message}
//
// Fields are checked in the alphabetical order of their names, as the C++ codec does (nlohmann-json
// keeps object keys sorted), so that a message with two bad fields gets the same error from both.

const isObject = (v) => v !== null && typeof v === "object" && !Array.isArray(v);
const sortedEntries = (o) => Object.keys(o).sort().map((k) => [k, o[k]]);

function fail(code, message, seq) {
  const r = { ok: false, code, message };
  if (seq !== undefined) r.seq = seq;
  return r;
}

function show(v) {
  let s;
  try {
    s = JSON.stringify(v);
  } catch {
    s = String(v);
  }
  return s === undefined ? String(v) : s;
}

// JSON.parse turns 1e400 into Infinity where the C++ parser refuses the text; refuse it here too.
function allFinite(v) {
  if (typeof v === "number") return Number.isFinite(v);
  if (Array.isArray(v)) return v.every(allFinite);
  if (isObject(v)) return Object.values(v).every(allFinite);
  return true;
}

// Nesting deeper than messages.json's max_json_depth is refused before parsing, as the C++ codec does.
function tooDeep(text, maxDepth) {
  let depth = 0;
  let inString = false;
  for (let i = 0; i < text.length; ++i) {
    const c = text[i];
    if (inString) {
      if (c === "\\") ++i;
      else if (c === '"') inString = false;
    } else if (c === '"') inString = true;
    else if (c === "[" || c === "{") {
      if (++depth > maxDepth) return true;
    } else if (c === "]" || c === "}") --depth;
  }
  return false;
}

function collectViewFields(node, prefix, out) {
  for (const [key, value] of sortedEntries(node)) {
    const path = prefix ? `${prefix}.${key}` : key;
    if (isObject(value) && "fields" in value) {
      collectViewFields(value.fields, path, out);
    } else if (isObject(value) && "type" in value) {
      out.set(path, { path, ...value });
    }
  }
  return out;
}

function viewRange(spec) {
  if (spec.type === "enum") return "one of " + spec.values.map((v) => `"${v}"`).join(" ");
  if (spec.type === "integer" && spec.values) return "one of " + spec.values.join(" ");
  let s = `${spec.type === "integer" ? "an integer" : "a number"} in [${spec.min}, ${spec.max}]`;
  if (spec.unit) s += " " + spec.unit;
  if (spec.type === "number_array") s = `an array of ${spec.length} numbers, each ${s.slice(2)}`;
  if (spec.nullable) s += " or null";
  return s;
}

function checkViewValue(spec, v) {
  const err = (code) => ({ code, message: `view.${spec.path} must be ${viewRange(spec)}, got ${show(v)}` });
  const inRange = (x) => Number.isFinite(x) && x >= spec.min && x <= spec.max;
  if (spec.nullable && v === null) return null;
  switch (spec.type) {
    case "number":
      if (typeof v !== "number") return err("bad_field");
      return inRange(v) ? null : err("out_of_range");
    case "integer":
      if (typeof v !== "number" || !Number.isInteger(v)) return err("bad_field");
      if (spec.values) return spec.values.includes(v) ? null : err("out_of_range");
      return v >= spec.min && v <= spec.max ? null : err("out_of_range");
    case "enum":
      if (typeof v !== "string") return err("bad_field");
      return spec.values.includes(v) ? null : err("out_of_range");
    case "number_array":
      if (!Array.isArray(v) || v.length !== spec.length) return err("bad_field");
      for (const e of v) {
        if (typeof e !== "number") return err("bad_field");
        if (!inRange(e)) return err("out_of_range");
      }
      return null;
    default:
      return err("internal");
  }
}

function messageRange(f) {
  if (f.type === "enum") return "one of " + f.values.map((v) => `"${v}"`).join(" ");
  if (f.values) return "one of " + f.values.join(" ");
  if (f.type === "integer" || f.type === "number") {
    let s = f.type === "integer" ? "an integer" : "a number";
    if ("min" in f) s += ` in [${f.min}, ${f.max}]`;
    return s;
  }
  if (f.type === "string" && f.max_length) return `a string of at most ${f.max_length} bytes`;
  return f.type === "object" ? "an object" : `a ${f.type}`;
}

function utf8Length(s) {
  return new TextEncoder().encode(s).length;
}

function checkMessageField(type, name, f, v) {
  const err = (code) => ({ code, message: `${type}.${name} must be ${messageRange(f)}${f.nullable ? " or null" : ""}, got ${show(v)}` });
  if (f.nullable && v === null) return null;
  switch (f.type) {
    case "string":
    case "enum":
      if (typeof v !== "string") return err("bad_field");
      if (f.type === "enum") return f.values.includes(v) ? null : err("out_of_range");
      return f.max_length && utf8Length(v) > f.max_length ? err("out_of_range") : null;
    case "boolean":
      return typeof v === "boolean" ? null : err("bad_field");
    case "object":
      return isObject(v) ? null : err("bad_field");
    case "integer":
    case "number":
      if (typeof v !== "number" || (f.type === "integer" && !Number.isInteger(v))) return err("bad_field");
      if (f.values) return f.values.includes(v) ? null : err("out_of_range");
      if ("min" in f && !(v >= f.min && v <= f.max)) return err("out_of_range");
      return null;
    default:
      return err("internal");
  }
}

export function createProtocol(definition) {
  const viewFields = collectViewFields(definition.view, "", new Map());
  const frame = definition.frame;
  const fieldOffset = Object.fromEntries(frame.fields.map((f) => [f.name, f]));
  const encodingNames = [];
  for (const e of definition.encodings) encodingNames[e.id] = e.name;
  const presets = definition.presets;

  function defaultView() {
    const view = {};
    for (const spec of viewFields.values()) setPath(view, spec.path, structuredClone(spec.default));
    return view;
  }

  function setPath(obj, path, value) {
    const parts = path.split(".");
    let o = obj;
    for (const p of parts.slice(0, -1)) o = o[p] ??= {};
    o[parts[parts.length - 1]] = value;
  }

  function isGroup(path) {
    for (const p of viewFields.keys()) if (p.startsWith(path + ".")) return true;
    return false;
  }

  function walk(node, prefix, out) {
    for (const [key, value] of sortedEntries(node)) {
      const path = prefix ? `${prefix}.${key}` : key;
      const spec = viewFields.get(path);
      if (spec) {
        const e = checkViewValue(spec, value);
        if (e) return e;
        out.push([path, value]);
      } else if (isGroup(path)) {
        if (!isObject(value)) return { code: "bad_field", message: `view.${path} must be an object, got ${show(value)}` };
        const e = walk(value, path, out);
        if (e) return e;
      }
    }
    return null;
  }

  // Applies a partial view; all or nothing. Returns {ok: true, view} (a new object) or an error.
  function applyViewPatch(view, patch) {
    if (!isObject(patch)) return fail("bad_field", `view must be a JSON object, got ${show(patch)}`);
    const assignments = [];
    const e = walk(patch, "", assignments);
    if (e) return fail(e.code, e.message);
    const updated = structuredClone(view);
    for (const [path, value] of assignments) setPath(updated, path, structuredClone(value));
    return { ok: true, view: updated };
  }

  function parseClientMessage(text) {
    const maxDepth = definition.messages.max_json_depth;
    if (tooDeep(text, maxDepth)) return fail("bad_message", `a message may nest arrays and objects at most ${maxDepth} deep`);
    let doc;
    try {
      doc = JSON.parse(text);
    } catch (e) {
      return fail("bad_json", `message is not valid JSON: ${e.message}`);
    }
    if (!allFinite(doc)) return fail("bad_json", "message is not valid JSON: a number is out of range");
    if (!isObject(doc)) return fail("bad_message", 'a message must be a JSON object with a string "type"');
    let seq;
    if (typeof doc.seq === "number" && Number.isInteger(doc.seq) && doc.seq >= 0 && doc.seq <= 4294967295) seq = doc.seq;
    if (typeof doc.type !== "string") return fail("bad_message", 'a message must be a JSON object with a string "type"', seq);
    const schema = definition.messages.client;
    const spec = Object.hasOwn(schema, doc.type) ? schema[doc.type] : undefined;
    if (!spec) return fail("unknown_type", `type must be one of ${Object.keys(schema).sort().join(", ")}, got ${show(doc.type)}`, seq);
    for (const [name, f] of sortedEntries(spec.fields)) {
      if (!Object.hasOwn(doc, name)) {
        if (f.required) return fail("bad_message", `${doc.type}.${name} is required (${messageRange(f)})`, seq);
        continue;
      }
      const e = checkMessageField(doc.type, name, f, doc[name]);
      if (e) return fail(e.code, e.message, seq);
    }
    const r = { ok: true, message: doc };
    if (seq !== undefined) r.seq = seq;
    return r;
  }

  // The partial view a preset stands for: its window, and its mode and slab thickness where it
  // sets them (the C++ proto::presetViewPatch).
  function presetViewPatch(preset) {
    const patch = { window: { level: preset.level, width: preset.width } };
    if (preset.mode !== undefined) patch.mode = preset.mode;
    if (preset.thickness_mm !== undefined) patch.slab = { thickness_mm: preset.thickness_mm };
    return patch;
  }

  // A checked "view" message applied to a view: its preset's view, then its partial view.
  function applyViewCommand(view, message) {
    let updated = structuredClone(view);
    if (message.type === "view" && "preset" in message) {
      const p = presets.find((x) => x.name === message.preset);
      if (!p) return fail("out_of_range", `view.preset must be one of ${presets.map((x) => `"${x.name}"`).join(" ")}, got ${show(message.preset)}`);
      const r = applyViewPatch(updated, presetViewPatch(p));
      if (!r.ok) return r;
      updated = r.view;
    }
    if ("view" in message) {
      const r = applyViewPatch(updated, message.view);
      if (!r.ok) return r;
      updated = r.view;
    }
    return { ok: true, view: updated };
  }

  function encodeFrameHeader(h) {
    const bytes = new Uint8Array(frame.header_bytes);
    const dv = new DataView(bytes.buffer);
    const values = { ...h, version: h.version ?? frame.version, header_bytes: frame.header_bytes };
    for (const f of frame.fields) {
      if (f.type === "bytes4") bytes.set(new TextEncoder().encode(frame.magic), f.offset);
      else if (f.type === "u8") dv.setUint8(f.offset, values[f.name] ?? 0);
      else if (f.type === "u16") dv.setUint16(f.offset, values[f.name] ?? 0, true);
      else if (f.type === "u32") dv.setUint32(f.offset, values[f.name] ?? 0, true);
    }
    return bytes;
  }

  function decodeFrame(data) {
    const bytes = data instanceof Uint8Array ? data : new Uint8Array(data);
    const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    const bad = (what) => fail("corrupt_data", `pair frame: ${what}`);
    if (bytes.length < 8) return bad(`message of ${bytes.length} bytes is shorter than the 8-byte preamble`);
    if (new TextDecoder().decode(bytes.subarray(0, 4)) !== frame.magic) return bad("magic must be SLBC");
    const h = {};
    const minHeader = frame.min_header_bytes ?? frame.header_bytes;
    // header_bytes first: a field is read only when the header covers it (a version-1 header ends at 44).
    const headerBytes = bytes.length >= 8 ? dv.getUint16(6, true) : 0;
    for (const f of frame.fields) {
      if (f.type === "bytes4") continue;
      const end = f.offset + (f.type === "u8" ? 1 : f.type === "u16" ? 2 : 4);
      if (end > bytes.length || (f.offset >= minHeader && end > headerBytes)) {
        h[f.name] = 0;
        continue;
      }
      h[f.name] = f.type === "u8" ? dv.getUint8(f.offset) : f.type === "u16" ? dv.getUint16(f.offset, true) : dv.getUint32(f.offset, true);
    }
    if (h.version < 1) return bad(`version must be at least 1, got ${h.version}`);
    if (h.header_bytes < minHeader) return bad(`header_bytes must be at least ${minHeader}, got ${h.header_bytes}`);
    if (h.header_bytes > bytes.length) return bad(`header_bytes ${h.header_bytes} exceeds the message's ${bytes.length} bytes`);
    if (h.bits !== 8 && h.bits !== 16) return bad(`bits must be 8 or 16, got ${h.bits}`);
    if (encodingNames[h.encoding] === undefined) return bad(`encoding must be an id of "encodings", got ${h.encoding}`);
    if (h.width === 0 || h.height === 0) return bad(`width and height must be positive, got ${h.width}x${h.height}`);
    const total = h.header_bytes + h.left_bytes + h.right_bytes;
    if (total !== bytes.length) return bad(`header_bytes + left_bytes + right_bytes = ${total} but the message has ${bytes.length} bytes`);
    if (encodingNames[h.encoding] === "raw") {
      const expected = h.width * h.height * (h.bits / 8);
      if (h.left_bytes !== expected || h.right_bytes !== expected) return bad(`raw payloads must be ${expected} bytes`);
    }
    h.encoding_name = encodingNames[h.encoding];
    h.final = (h.flags & frame.flags.final) !== 0;
    h.mono = (h.flags & frame.flags.mono) !== 0;
    const left = bytes.subarray(h.header_bytes, h.header_bytes + h.left_bytes);
    const right = bytes.subarray(h.header_bytes + h.left_bytes, total);
    return { ok: true, header: h, left, right };
  }

  // Raw payloads as pixel arrays (Uint8Array or Uint16Array, rows from the top).
  function rawPixels(header, payload) {
    if (header.bits === 8) return payload;
    const out = new Uint16Array(header.width * header.height);
    const dv = new DataView(payload.buffer, payload.byteOffset, payload.byteLength);
    for (let i = 0; i < out.length; ++i) out[i] = dv.getUint16(2 * i, true);
    return out;
  }

  return {
    definition,
    version: definition.protocol_version,
    endpoint: definition.endpoint,
    errorCodes: definition.error_codes,
    encodingNames,
    presets,
    presetViewPatch,
    frameFields: fieldOffset,
    defaultView,
    applyViewPatch,
    parseClientMessage,
    applyViewCommand,
    encodeFrameHeader,
    decodeFrame,
    rawPixels,
  };
}

// Browser: fetches messages.json (by default the one beside this module's folder) and builds the codec.
export async function loadProtocol(url = new URL("../messages.json", import.meta.url)) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`cannot load ${url}: ${response.status}`);
  return createProtocol(await response.json());
}
