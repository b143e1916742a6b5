#!/usr/bin/env python3
"""Writes the conformance vectors (messages.json, frames.json) from the cases below.

The vectors are data that every implementation (the C++ codec in proto/src, the JavaScript one in
proto/js) must answer the same way; this script only spares writing frame bytes by hand. The frame
layout here is written from PROTOCOL.md, independently of both codecs. Run: python3 generate.py
"""
import json
import struct

MESSAGES = [
    # (name, text, expected code or "ok", expected seq or None, expected view fields after applying)
    ("open", '{"type": "open", "volume": "phantom"}', "ok", None, None),
    ("open with a view", '{"type": "open", "volume": "phantom", "seq": 3, "view": {"zoom": 2}}', "ok", 3, {"zoom": 2}),
    ("view", '{"type": "view", "seq": 1, "view": {"window": {"level": 40, "width": 400}}}', "ok", 1,
     {"window.level": 40, "window.width": 400, "zoom": 1}),
    ("view with an integral float seq", '{"type": "view", "seq": 2.0, "view": {}}', "ok", 2, None),
    ("view with a preset", '{"type": "view", "seq": 5, "preset": "bone"}', "ok", 5,
     {"window.level": 400, "window.width": 1800}),
    ("preset then view", '{"type": "view", "seq": 6, "preset": "lung", "view": {"window": {"width": 1000}}}', "ok", 6,
     {"window.level": -600, "window.width": 1000}),
    ("a preset with a slab sets its mode and thickness",
     '{"type": "view", "seq": 6, "preset": "emphysema", "view": {"slab": {"center_mm": 4}}}', "ok", 6,
     {"window.level": -850, "window.width": 200, "mode": "minip", "slab.thickness_mm": 8, "slab.center_mm": 4}),
    ("null thickness", '{"type": "view", "seq": 7, "view": {"slab": {"thickness_mm": null}}}', "ok", 7,
     {"slab.thickness_mm": None}),
    ("unknown fields are ignored", '{"type": "view", "seq": 8, "future": 1, "view": {"future": {"x": 1}, "zoom": 3}}',
     "ok", 8, {"zoom": 3}),
    ("all view fields", json.dumps({"type": "view", "seq": 9, "view": {
        "window": {"level": 50, "width": 350}, "slab": {"center_mm": -10, "thickness_mm": 15, "samples_per_slice": 2},
        "rotation": {"x_deg": 30, "y_deg": -720}, "mode": "mean", "depth_falloff_per_mm": 0.01,
        "stereo": {"parallax_deg": 0, "distance_mm": 500}, "zoom": 1.5, "pan_mm": [3, -4],
        "image": {"width": 256, "height": 128, "bits": 16}}}), "ok", 9,
     {"mode": "mean", "pan_mm": [3, -4], "image.bits": 16, "rotation.y_deg": -720, "stereo.parallax_deg": 0}),
    ("settings", '{"type": "settings", "encoding": "raw", "interactive": false, "interactive_scale": 2, "jpeg_quality": 70}',
     "ok", None, None),
    ("ping", '{"type": "ping", "id": 4}', "ok", None, None),
    ("ping without id", '{"type": "ping"}', "ok", None, None),
    ("stats", '{"type": "stats"}', "ok", None, None),
    ("ack", '{"type": "ack", "seq": 7}', "ok", 7, None),
    ("keyframe", '{"type": "keyframe"}', "ok", None, None),
    ("settings offering h264", '{"type": "settings", "interactive_encoding": "h264"}', "ok", None, None),
    ("h264 is no final encoding", '{"type": "settings", "seq": 31, "encoding": "h264"}', "out_of_range", 31, None),
    ("settings offering jpeg_ls for slow links", '{"type": "settings", "slow_link_encoding": "jpeg_ls"}', "ok", None, None),
    ("slow_link_encoding back to null", '{"type": "settings", "slow_link_encoding": null}', "ok", None, None),
    ("zstd is no slow_link_encoding", '{"type": "settings", "seq": 32, "slow_link_encoding": "zstd"}', "out_of_range", 32, None),
    ("jpeg_ls as the final encoding", '{"type": "settings", "encoding": "jpeg_ls"}', "ok", None, None),
    ("not JSON", '{"type": "view",', "bad_json", None, None),
    ("empty text", '', "bad_json", None, None),
    ("number out of double range", '{"type": "ping", "x": 1e400}', "bad_json", None, None),
    ("array", '[1, 2]', "bad_message", None, None),
    ("string", '"view"', "bad_message", None, None),
    ("no type", '{"seq": 4}', "bad_message", 4, None),
    ("type not a string", '{"type": 3, "seq": 5}', "bad_message", 5, None),
    ("unknown type", '{"type": "teleport", "seq": 6}', "unknown_type", 6, None),
    ("type from Object.prototype", '{"type": "constructor"}', "unknown_type", None, None),
    ("missing volume", '{"type": "open"}', "bad_message", None, None),
    ("volume not a string", '{"type": "open", "volume": 1}', "bad_field", None, None),
    ("volume too long", json.dumps({"type": "open", "volume": "x" * 129}), "out_of_range", None, None),
    ("missing seq", '{"type": "view", "view": {}}', "bad_message", None, None),
    ("seq a string", '{"type": "view", "seq": "1"}', "bad_field", None, None),
    ("seq fractional", '{"type": "view", "seq": 1.5}', "bad_field", None, None),
    ("seq negative", '{"type": "view", "seq": -1}', "out_of_range", None, None),
    ("seq over u32", '{"type": "view", "seq": 4294967296}', "out_of_range", None, None),
    ("seq a boolean", '{"type": "view", "seq": true}', "bad_field", None, None),
    ("view not an object", '{"type": "view", "seq": 10, "view": [1]}', "bad_field", 10, None),
    ("preset not a string", '{"type": "view", "seq": 11, "preset": 3}', "bad_field", 11, None),
    ("unknown preset", '{"type": "view", "seq": 12, "preset": "xray"}', "out_of_range", 12, None),
    ("zoom a string", '{"type": "view", "seq": 13, "view": {"zoom": "2"}}', "bad_field", 13, None),
    ("zoom zero", '{"type": "view", "seq": 14, "view": {"zoom": 0}}', "out_of_range", 14, None),
    ("window not an object", '{"type": "view", "seq": 15, "view": {"window": 5}}', "bad_field", 15, None),
    ("window width zero", '{"type": "view", "seq": 16, "view": {"window": {"width": 0}}}', "out_of_range", 16, None),
    ("bad mode", '{"type": "view", "seq": 17, "view": {"mode": "xray"}}', "out_of_range", 17, None),
    ("mode a number", '{"type": "view", "seq": 18, "view": {"mode": 1}}', "bad_field", 18, None),
    ("bits 12", '{"type": "view", "seq": 19, "view": {"image": {"bits": 12}}}', "out_of_range", 19, None),
    ("width fractional", '{"type": "view", "seq": 20, "view": {"image": {"width": 10.5}}}', "bad_field", 20, None),
    ("width over the schema", '{"type": "view", "seq": 21, "view": {"image": {"width": 9000}}}', "out_of_range", 21, None),
    ("pan of one number", '{"type": "view", "seq": 22, "view": {"pan_mm": [1]}}', "bad_field", 22, None),
    ("pan out of range", '{"type": "view", "seq": 23, "view": {"pan_mm": [1, 1e9]}}', "out_of_range", 23, None),
    ("thickness null is fine but not a string", '{"type": "view", "seq": 24, "view": {"slab": {"thickness_mm": "1"}}}',
     "bad_field", 24, None),
    ("parallax over 45", '{"type": "view", "seq": 25, "view": {"stereo": {"parallax_deg": 46}}}', "out_of_range", 25, None),
    ("bad encoding", '{"type": "settings", "encoding": "gif"}', "out_of_range", None, None),
    ("encoding a number", '{"type": "settings", "encoding": 0}', "bad_field", None, None),
    ("interactive not a boolean", '{"type": "settings", "interactive": 1}', "bad_field", None, None),
    ("interactive scale 3", '{"type": "settings", "interactive_scale": 3}', "out_of_range", None, None),
    ("jpeg quality 0", '{"type": "settings", "jpeg_quality": 0, "seq": 26}', "out_of_range", 26, None),
    ("ping id a string", '{"type": "ping", "id": "a"}', "bad_field", None, None),
    ("ack without seq", '{"type": "ack"}', "bad_message", None, None),
    ("ack seq negative", '{"type": "ack", "seq": -1}', "out_of_range", None, None),
    ("nested 33 deep", '{"type": "view", "seq": 27, "view": {"zoom": ' + "[" * 32 + "]" * 32 + '}}', "bad_message", None, None),
    ("nested 32 deep is only a bad field", '{"type": "view", "seq": 28, "view": {"zoom": ' + "[" * 30 + "]" * 30 + '}}',
     "bad_field", 28, None),
    ("brackets inside strings do not count", json.dumps({"type": "open", "volume": "[" * 100}), "ok",
     None, None),
]


def frame(fields, left=b"", right=b"", **override):
    h = dict(magic=b"SLBC", version=1, header_bytes=44, frame_id=1, seq=0, width=2, height=2, bits=8, encoding=0,
             flags=1, quality=0, left_bytes=len(left), right_bytes=len(right), render_us=1500, encode_us=20)
    h.update(fields)
    h.update(override)
    head = struct.pack("<4sHHIIIIBBBBIIII", h["magic"], h["version"], h["header_bytes"], h["frame_id"], h["seq"],
                       h["width"], h["height"], h["bits"], h["encoding"], h["flags"], h["quality"], h["left_bytes"],
                       h["right_bytes"], h["render_us"], h["encode_us"])
    return head, h


def valid(name, fields, left, right, extra=b""):
    head, h = frame(fields, left, right)
    if fields.get("header_bytes", 44) > 44:
        head = head + extra
    data = head + left + right
    header = {k: v for k, v in h.items() if k != "magic"}
    return {"name": name, "hex": data.hex(), "expect": "ok", "header": header, "left_hex": left.hex(),
            "right_hex": right.hex()}


def invalid(name, data):
    return {"name": name, "hex": data.hex(), "expect": "corrupt_data"}


raw8 = bytes([0, 64, 128, 255])
raw16 = struct.pack("<4H", 0, 1000, 40000, 65535)
FRAMES = [
    valid("raw 8-bit 2x2 final", {}, raw8, bytes([1, 2, 3, 4])),
    valid("raw 16-bit 2x2 interactive", {"bits": 16, "flags": 0, "frame_id": 9, "seq": 4294967295}, raw16, raw16),
    valid("jpeg payloads of any size", {"encoding": 4, "quality": 85, "width": 640, "height": 480, "flags": 3},
          b"\xff\xd8\xff\xd9", b"\xff\xd8\xff\xd9"),
    valid("h264: one access unit on the left, none on the right",
          {"encoding": 5, "width": 512, "height": 512, "flags": 8}, b"\x00\x00\x00\x01\x67", b""),
    valid("zstd_delta", {"encoding": 2, "width": 512, "height": 512}, b"\x28\xb5\x2f\xfd", b"\x28\xb5\x2f\xfd\x00"),
    # Whole JPEG-LS streams of an 8 x 6 16-bit image an eye (CharLS, NEAR 0), ending in EOI as every one must.
    valid("jpeg_ls 16-bit final", {"encoding": 6, "bits": 16, "width": 8, "height": 6}, bytes.fromhex(
        "ffd8fff7000b100006000801011100fff8000d01ffff0012004301140040ffda00080101000000008c8264151fa8f67f947a"
        "a3b00005d63214fc9908c8221d1902fb8099851fb0e34793fea3c51e887201b9d201d1d28ed86da38901991004c9b0d147"
        "1406a38d1bb0c8c8402643469a3561868ca825464640ffd9"), bytes.fromhex(
        "ffd8fff7000b100006000801011100fff8000d01ffff0012004301140040ffda000801010000000040d320990547ea3d9fe5"
        "1ea8ec0001758c853f26423208874640bee0266147ec38d1e4ff5478a3d10e40373a403a3a51db0db4712033220099361a"
        "28e280d471a37619190804c868d346ac30d19504a8c8c800ffd9")),
    valid("a longer header of a later version", {"version": 2, "header_bytes": 48}, raw8, raw8, extra=b"\x07\x00\x00\x00"),
]
good_head, _ = frame({}, raw8, raw8)
FRAMES += [
    invalid("empty", b""),
    invalid("shorter than the preamble", b"SLBC\x01"),
    invalid("bad magic", b"SLBD" + good_head[4:] + raw8 + raw8),
    invalid("version 0", frame({"version": 0}, raw8, raw8)[0] + raw8 + raw8),
    invalid("header_bytes below 44", frame({"header_bytes": 40}, raw8, raw8)[0] + raw8 + raw8),
    invalid("header_bytes past the end", frame({"header_bytes": 200}, raw8, raw8)[0] + raw8 + raw8),
    invalid("header cut short", good_head[:30]),
    invalid("bits 12", frame({"bits": 12}, raw8, raw8)[0] + raw8 + raw8),
    invalid("unknown encoding", frame({"encoding": 9}, raw8, raw8)[0] + raw8 + raw8),
    invalid("zero width", frame({"width": 0}, raw8, raw8)[0] + raw8 + raw8),
    invalid("payload sizes past the end", frame({"right_bytes": 5}, raw8, raw8)[0] + raw8 + raw8),
    invalid("trailing bytes", good_head + raw8 + raw8 + b"\x00"),
    invalid("raw payload of the wrong size", frame({"width": 3}, raw8, raw8)[0] + raw8 + raw8),
    invalid("sizes that overflow 32 bits", frame({"left_bytes": 0xFFFFFFFF, "right_bytes": 5}, raw8, raw8)[0] + raw8 + raw8),
]


def main():
    messages = []
    for name, text, expect, seq, view in MESSAGES:
        case = {"name": name, "text": text, "expect": expect}
        if seq is not None:
            case["seq"] = seq
        if view is not None:
            case["view_after"] = view
        messages.append(case)
    doc = {"doc": "Client messages and what every codec must answer: expect is ok or the error code; seq is the "
                  "seq the error (or the message) carries; view_after lists fields (dotted paths) of the default "
                  "view after a view or open message is applied to it.", "cases": messages}
    with open("messages.json", "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    with open("frames.json", "w") as f:
        json.dump({"doc": "Pair frames as hex: expect ok (with the header fields and payloads a decoder must "
                          "return) or the error code a decoder must refuse them with.", "cases": FRAMES}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
