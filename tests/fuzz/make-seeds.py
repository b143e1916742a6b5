#!/usr/bin/env python3
"""Writes the small seed corpus in tests/fuzz/corpus/ (committed; rerun only to change it).

Client messages and pair frames come from the conformance vectors (proto/vectors), so the seeds
follow the protocol; NIfTI, NRRD and the DICOM child's reply are built here, a few bytes each. The
DICOM seeds are tests/volume/data's files (copied by hand)."""
import json
import os
import struct

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(os.path.dirname(here))
corpus = os.path.join(here, "corpus")


def put(target, name, data):
    os.makedirs(os.path.join(corpus, target), exist_ok=True)
    with open(os.path.join(corpus, target, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


messages = json.load(open(os.path.join(root, "proto/vectors/messages.json")))["cases"]
for n, case in enumerate(messages):
    put("fuzz_client_message", "vector-%02d" % n, case["text"])

for n, patch in enumerate([
        '{"window": {"level": 400, "width": 1800}, "slab": {"thickness_mm": 37.5}, "mode": "mean"}',
        '{"preset": "lung"}', '{"rotation": {"x_deg": 30, "y_deg": -15}}', '{"stereo": {"parallax_deg": 4}}',
        '{"image": {"width": 256, "height": 256, "bits": 16}}', '{}', '{"slab": {"center_mm": -12.5}}']):
    put("fuzz_view_codec", "patch-%02d" % n, patch)

frames = json.load(open(os.path.join(root, "proto/vectors/frames.json")))["cases"]
for n, case in enumerate(frames):
    put("fuzz_pair_frame", "vector-%02d" % n, bytes.fromhex(case["hex"]))

# NIfTI-1, 3x2x2 int16, qform and sform set.
hdr = bytearray(348)
struct.pack_into("<i", hdr, 0, 348)
struct.pack_into("<8h", hdr, 40, 3, 3, 2, 2, 1, 1, 1, 1)
struct.pack_into("<hh", hdr, 70, 4, 16)  # DT_INT16, 16 bits
struct.pack_into("<8f", hdr, 76, 1, 0.7, 0.9, 2.5, 1, 1, 1, 1)
struct.pack_into("<fff", hdr, 108, 352, 1, -1000)  # vox_offset, scl_slope, scl_inter
struct.pack_into("<hh", hdr, 252, 1, 1)
struct.pack_into("<6f", hdr, 256, 0, 0, 0, -10, 20, -30)
struct.pack_into("<12f", hdr, 280, 0.7, 0, 0, -10, 0, 0.9, 0, 20, 0, 0, 2.5, -30)
hdr[344:348] = b"n+1\0"
put("fuzz_nifti", "int16-3x2x2.nii", bytes(hdr) + bytes(4) + struct.pack("<12h", *range(12)))

nrrd = ("NRRD0004\ntype: short\ndimension: 3\nsizes: 3 2 2\nspace: left-posterior-superior\n"
        "space directions: (0.7,0,0) (0,0.9,0) (0,0,2.5)\nspace origin: (-10,20,-30)\nencoding: raw\n"
        "endian: little\n\n").encode() + struct.pack("<12h", *range(-6, 6))
put("fuzz_nrrd", "short-3x2x2.nrrd", nrrd)
put("fuzz_nrrd", "ascii-2x2x1.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 1\nencoding: ascii\n\n1 2 3 4\n")


def record(kind, payload):
    return kind + struct.pack("<I", len(payload)) + payload


vol = struct.pack("<3i", 2, 2, 1) + struct.pack("<6d", 0.5, 0.5, 1, -1, 2, -3) + struct.pack("<I", 4) + b"nameCT"
put("fuzz_dicom_reply", "volume", record(b"F", b"/s/a.dcm") + record(b"P", struct.pack("<d", 0.5) + b"half") +
    record(b"W", b"a warning") + record(b"V", vol) + struct.pack("<4h", -1000, 0, 400, 1200))
put("fuzz_dicom_reply", "error", record(b"F", b"/s/b.dcm") + record(b"E", bytes([11]) + b"/s/b.dcm: corrupt"))
