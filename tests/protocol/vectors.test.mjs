// The conformance vectors (proto/vectors) through the JavaScript codec (proto/js); the C++ codec runs
// the same files in ProtocolVectorsTest.cpp. Run: node --test tests/protocol/vectors.test.mjs
import { test } from "node:test";
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import { createProtocol } from "../../proto/js/slabcast-proto.mjs";

const root = new URL("../../proto/", import.meta.url);
const read = (name) => JSON.parse(readFileSync(fileURLToPath(new URL(name, root)), "utf8"));
const proto = createProtocol(read("messages.json"));

const fromHex = (hex) => Uint8Array.from(hex.match(/../g) ?? [], (b) => parseInt(b, 16));
const toHex = (bytes) => Array.from(bytes, (b) => b.toString(16).padStart(2, "0")).join("");

test("client message vectors", () => {
  const { cases } = read("vectors/messages.json");
  assert.ok(cases.length > 20);
  for (const c of cases) {
    const parsed = proto.parseClientMessage(c.text);
    let code = "ok";
    let view = proto.defaultView();
    if (!parsed.ok) {
      code = parsed.code;
      assert.ok(parsed.message.length > 0, c.name);
    } else if (parsed.message.type === "view" || parsed.message.type === "open") {
      const r = proto.applyViewCommand(view, parsed.message);
      if (r.ok) view = r.view;
      else code = r.code;
    }
    assert.equal(code, c.expect, c.name);
    if ("seq" in c) assert.equal(parsed.seq, c.seq, c.name);
    for (const [path, value] of Object.entries(c.view_after ?? {})) {
      const got = path.split(".").reduce((o, k) => o[k], view);
      assert.deepEqual(got, value, `${c.name}: ${path}`);
    }
  }
});

test("frame vectors", () => {
  const { cases } = read("vectors/frames.json");
  assert.ok(cases.length > 10);
  for (const c of cases) {
    const bytes = fromHex(c.hex);
    const f = proto.decodeFrame(bytes);
    if (c.expect !== "ok") {
      assert.equal(f.ok, false, c.name);
      assert.equal(f.code, c.expect, c.name);
      continue;
    }
    assert.equal(f.ok, true, `${c.name}: ${f.message}`);
    for (const [k, v] of Object.entries(c.header)) assert.equal(f.header[k], v, `${c.name}: ${k}`);
    assert.equal(toHex(f.left), c.left_hex, c.name);
    assert.equal(toHex(f.right), c.right_hex, c.name);
    if (f.header.header_bytes === 48) {
      const head = proto.encodeFrameHeader(f.header);
      assert.equal(toHex(head), c.hex.slice(0, 96), `${c.name}: re-encoded header`);
    }
  }
});

test("defaults and presets come from messages.json", () => {
  const v = proto.defaultView();
  assert.equal(v.window.level, -600);
  assert.equal(v.image.width, 512);
  assert.equal(v.slab.thickness_mm, 15);
  const emphysema = proto.presets.find((p) => p.name === "emphysema");
  assert.deepEqual([emphysema.mode, emphysema.thickness_mm], ["minip", 8]);
  const bone = proto.presets.find((p) => p.name === "bone");
  assert.deepEqual([bone.level, bone.width], [400, 1800]);
  assert.deepEqual(proto.encodingNames, ["raw", "zstd", "zstd_delta", "png", "jpeg", "h264", "jpeg_ls"]);
  assert.equal(proto.endpoint.path, "/stream");
});
