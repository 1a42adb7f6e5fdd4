#!/usr/bin/python3
"""Hostile-file corpus for the z-stack reader: mutations of small valid stacks.

Writes tests/io/fixtures/fuzz/: a few hundred small TIFFs and manifest.json. The seeds are
small valid stacks of every flavour the reader handles (classic and BigTIFF, both byte
orders, striped and tiled, plain / ImageJ / OME, chunky and planar RGB, uncompressed,
deflate, LZW and PackBits, 8/16/32-bit integer and float). Each seed is then damaged in
the ways real broken files are: huge image, strip and tile sizes, strip/tile arrays with
the wrong count, offsets and byte counts past the end of the file, IFD chains that loop
or point outside the file, absurd sample layouts, wrong compression, metadata declaring
far more planes than exist, truncation at several lengths, and seeded random byte flips.
Inputs the libFuzzer target found (tests/fuzz) are kept in fuzz/found/ and listed too.

For every file the manifest records tifffile's reading, the reference that
tests/io/zstack_fuzz_corpus_test compares with: the main IFD chain's full-resolution
pages stacked, sample 0, in the reader's voxel type (shape, dtype, FNV-1a of the bytes),
or null where tifffile refuses the file. Each reference is read in a child process under
a 2 GB address-space limit and a timeout, as some of these files make readers allocate
without bound. The seeds use one channel and one time point, so the stacked pages are
what the reader's channel 0 / time 0 / sample 0 must be.

Regenerate (Debian's python3 with numpy and tifffile; tiffcp from libtiff-tools):

    /usr/bin/python3 datasets-scripts/make_fuzz_corpus.py

It takes a few minutes (a child process per reference); the same script gives the same
files (fixed seeds). After a libFuzzer run (tests/fuzz/README.md), add what it found:

    /usr/bin/python3 datasets-scripts/make_fuzz_corpus.py --add-found MERGED_DIR

and after a change of the reference conventions, without regenerating the files:

    /usr/bin/python3 datasets-scripts/make_fuzz_corpus.py --rereference
"""
import json
import os
import random
import shutil
import struct
import subprocess
import sys
import tempfile

import numpy as np
import tifffile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from make_zstack_fixture import fnv1a_fast, limit_child, our_dtype, page_array  # noqa: E402

OUT = os.path.join(HERE, "..", "tests", "io", "fixtures", "fuzz")


# ----------------------------------------------------------------------------- seeds

def ramp(shape, dtype, seed):
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 200, size=shape).astype(np.float64)
    a += np.arange(shape[-1])[None, ...] if len(shape) == 2 else 0
    if np.issubdtype(dtype, np.floating):
        return (a / 7.0).astype(dtype)
    info = np.iinfo(dtype)
    return np.clip(a * (1 + (info.max > 255) * 100), info.min, info.max).astype(dtype)


def tiffcp(src, dst, *args):
    subprocess.run(["tiffcp", *args, src, dst], check=True, capture_output=True)


def make_seeds(tmp):
    """name -> bytes of a small valid stack."""
    seeds = {}

    def write(name, data, **kw):
        path = os.path.join(tmp, name)
        tifffile.imwrite(path, data, **kw)
        seeds[name] = open(path, "rb").read()
        return path

    v16 = ramp((3, 12, 16), np.uint16, 1)
    plain = write("plain_le_u16.tif", v16, photometric="minisblack", rowsperstrip=4)
    write("plain_be_u8.tif", ramp((2, 9, 10), np.uint8, 2), byteorder=">",
          photometric="minisblack")
    write("big_le_tiled_u16.tif", ramp((2, 20, 40), np.uint16, 3), bigtiff=True,
          tile=(16, 16), photometric="minisblack")
    write("big_be_f32.tif", ramp((2, 8, 8), np.float32, 4), bigtiff=True, byteorder=">",
          photometric="minisblack", rowsperstrip=3)
    write("plain_le_i16.tif", (ramp((2, 6, 7), np.int16, 5) - 300).astype(np.int16),
          photometric="minisblack")
    write("plain_le_u32.tif", ramp((2, 5, 6), np.uint32, 6), photometric="minisblack")
    write("imagej_u16.tif", ramp((4, 10, 12), np.uint16, 7), imagej=True,
          resolution=(1 / 0.25, 1 / 0.25), metadata={"spacing": 1.5, "unit": "um", "axes": "ZYX"})
    write("imagej_u8.tif", ramp((3, 7, 9), np.uint8, 8), imagej=True, metadata={"axes": "ZYX"})
    write("ome_u8.ome.tif", ramp((3, 8, 10), np.uint8, 9), ome=True,
          metadata={"axes": "ZYX", "PhysicalSizeX": 0.2, "PhysicalSizeY": 0.2,
                    "PhysicalSizeZ": 1.0})
    write("ome_be_u16.ome.tif", ramp((2, 6, 8), np.uint16, 10), ome=True, byteorder=">",
          metadata={"axes": "ZYX"})
    write("planar_rgb_u8.tif", ramp((2, 3, 8, 9), np.uint8, 11), photometric="rgb",
          planarconfig="separate")
    write("chunky_rgb_u8.tif", ramp((2, 8, 9, 3), np.uint8, 12), photometric="rgb")
    write("deflate_u16.tif", v16, photometric="minisblack", rowsperstrip=5, compression="zlib")
    for codec, flag in (("lzw", "lzw"), ("packbits", "packbits"), ("zip_tiled", "zip")):
        out = os.path.join(tmp, codec + "_u16.tif")
        extra = ["-t", "-w", "16", "-l", "16"] if codec == "zip_tiled" else ["-r", "4"]
        tiffcp(plain, out, "-c", flag, *extra)
        seeds[codec + "_u16.tif"] = open(out, "rb").read()
    return seeds


# ----------------------------------------------------------------------------- mutations

TYPE_SIZE = {1: 1, 2: 1, 3: 2, 4: 4, 5: 8, 6: 1, 7: 1, 8: 2, 9: 4, 10: 8, 11: 4, 12: 8,
             16: 8, 17: 8, 18: 8}


class Layout:
    """Where the IFD entries of a file are, to patch them."""

    def __init__(self, data):
        self.data = data
        with tempfile.NamedTemporaryFile(suffix=".tif") as f:
            f.write(data)
            f.flush()
            with tifffile.TiffFile(f.name) as t:
                self.bo = t.byteorder
                self.big = t.is_bigtiff
                self.ifds = []
                for p in t.pages:
                    tags = {tag.code: (tag.offset, tag.dtype, tag.count, tag.valueoffset)
                            for tag in p.tags.values()}
                    self.ifds.append((p.offset, tags))

    def entry_fields(self, tag_offset):
        # entry: code(2) type(2) count(4|8) value(4|8)
        cnt_at = tag_offset + 4
        val_at = cnt_at + (8 if self.big else 4)
        return cnt_at, val_at

    def put(self, buf, at, size, value):
        fmt = self.bo + {1: "B", 2: "H", 4: "I", 8: "Q"}[size]
        value &= (1 << (8 * size)) - 1
        buf[at:at + size] = struct.pack(fmt, value)

    def set_value(self, buf, ifd, code, value, element=0):
        """Sets element `element` of tag `code` of IFD `ifd` (inline or in its array)."""
        tags = self.ifds[ifd][1]
        if code not in tags:
            return False
        off, dtype, count, valueoffset = tags[code]
        t = int(dtype)
        size = TYPE_SIZE.get(t, 4)
        at = valueoffset + element * size
        if element >= count or at + size > len(buf):
            return False
        self.put(buf, at, size, value)
        return True

    def set_count(self, buf, ifd, code, count):
        tags = self.ifds[ifd][1]
        if code not in tags:
            return False
        cnt_at, _ = self.entry_fields(tags[code][0])
        self.put(buf, cnt_at, 8 if self.big else 4, count)
        return True

    def set_next_ifd(self, buf, ifd, target):
        off = self.ifds[ifd][0]
        n_size = 8 if self.big else 2
        entry = 20 if self.big else 12
        fmt = self.bo + ("Q" if self.big else "H")
        n = struct.unpack(fmt, bytes(buf[off:off + n_size]))[0]
        at = off + n_size + n * entry
        self.put(buf, at, 8 if self.big else 4, target)


def mutations(name, data, rng):
    """(suffix, bytes) variants of one seed."""
    lay = Layout(data)
    out = []

    def variant(suffix, fn):
        buf = bytearray(data)
        if fn(buf) is not False:
            out.append((suffix, bytes(buf)))

    W, H, BPS, COMP, SPP, RPS, SBC, SO = 256, 257, 258, 259, 277, 278, 279, 273
    TW, TL, TO, TBC = 322, 323, 324, 325
    last = len(lay.ifds) - 1
    big = len(data) * 10
    for tag, label in ((W, "width"), (H, "height")):
        for v, vl in ((65535, "65535"), (0x7FFFFFFF, "2g"), (0, "0")):
            variant("%s_%s" % (label, vl), lambda b, t=tag, v=v: lay.set_value(b, 0, t, v))
        variant("%s_last_65535" % label, lambda b, t=tag: lay.set_value(b, last, t, 65535))
    for v in (0, 7, 64, 128):
        variant("bits_%d" % v, lambda b, v=v: lay.set_value(b, 0, BPS, v))
    for v in (0, 300):
        variant("spp_%d" % v, lambda b, v=v: lay.set_value(b, 0, SPP, v))
    for v, vl in ((5, "lzw"), (8, "deflate"), (32773, "packbits"), (99, "unknown"), (7, "jpeg")):
        variant("comp_%s" % vl, lambda b, v=v: lay.set_value(b, 0, COMP, v))
    for v, vl in ((0, "0"), (0x7FFFFFFF, "2g"), (1, "1")):
        variant("rps_%s" % vl, lambda b, v=v: lay.set_value(b, 0, RPS, v))
    for off_tag, cnt_tag, kind in ((SO, SBC, "strip"), (TO, TBC, "tile")):
        variant("%soffsets_count_1" % kind, lambda b, t=off_tag: lay.set_count(b, 0, t, 1))
        variant("%scounts_count_1" % kind, lambda b, t=cnt_tag: lay.set_count(b, 0, t, 1))
        variant("%soffsets_count_huge" % kind,
                lambda b, t=off_tag: lay.set_count(b, 0, t, 0x3FFFFFFF))
        variant("%soffset_past_end" % kind, lambda b, t=off_tag: lay.set_value(b, 0, t, big))
        variant("%soffset_zero" % kind, lambda b, t=off_tag: lay.set_value(b, 0, t, 0))
        variant("%scount_huge" % kind, lambda b, t=cnt_tag: lay.set_value(b, 0, t, 0x7FFFFFF0))
        variant("%scount_zero" % kind, lambda b, t=cnt_tag: lay.set_value(b, 0, t, 0))
        variant("%scount_short" % kind, lambda b, t=cnt_tag: lay.set_value(b, 0, t, 3))
        variant("%slast_offset_past_end" % kind,
                lambda b, t=off_tag: lay.set_value(b, last, t, len(data) - 2))
    variant("tilelength_553648160", lambda b: lay.set_value(b, 0, TL, 553648160))
    variant("tilewidth_65536", lambda b: lay.set_value(b, 0, TW, 65536))
    variant("tilewidth_0", lambda b: lay.set_value(b, 0, TW, 0))
    variant("ifd_loop_self", lambda b: lay.set_next_ifd(b, 0, lay.ifds[0][0]))
    variant("ifd_loop_first", lambda b: lay.set_next_ifd(b, last, lay.ifds[0][0]))
    variant("ifd_past_end", lambda b: lay.set_next_ifd(b, last, big))
    variant("ifd_into_data", lambda b: lay.set_next_ifd(b, last, len(data) // 2 & ~1))
    # Metadata declaring far more than the file holds.
    for old, new, label in ((b"images=", b"images=9999", "imagej_images"),
                            (b"slices=", b"slices=65535", "imagej_slices"),
                            (b'SizeZ="', b'SizeZ="65535', "ome_sizez"),
                            (b'SizeX="', b'SizeX="9', "ome_sizex"),
                            (b"urn:uuid:", b"urn:uuid:0", "ome_uuid")):
        at = data.find(old)
        if at >= 0:
            b = bytearray(data)
            b[at:at + len(old)] = new
            # Keep the length: overwrite following digits instead of inserting.
            b = b[:at + len(new)] + b[at + len(new) + (len(new) - len(old)):]
            out.append((label, bytes(b[:len(data)])))
    for frac in (0.1, 0.5, 0.9):
        out.append(("truncated_%d" % int(frac * 100), data[:max(8, int(len(data) * frac))]))
    for k in range(6):
        b = bytearray(data)
        for _ in range(1 + k * 3):
            b[rng.randrange(8, len(b))] = rng.randrange(256)
        out.append(("flip_%d" % k, bytes(b)))
    return out


# ----------------------------------------------------------------------------- references

def reference(path):
    """tifffile's reading of one file: pages of the main chain, sample 0."""
    import logging
    import warnings
    logging.disable(logging.CRITICAL)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with tifffile.TiffFile(path) as t:
                pages = [p for p in t.pages if not (getattr(p, "subfiletype", 0) & 1)]
                arrs = []
                for p in pages:
                    a = page_array(p, t.filehandle)
                    # Unusual bit depths are unpacked to uint16 by the fixture helper; the
                    # reader's type is the smallest of 8/16/32 bits that holds them.
                    if a.dtype == np.uint16 and p.bitspersample <= 8:
                        a = a.astype(np.uint8)
                    if a.dtype == np.uint16 and p.bitspersample > 16:
                        raise ValueError("unpacked to too few bits")
                    if p.planarconfig == 2 and p.samplesperpixel > 1:
                        a = a[0]
                    elif a.ndim == 3:
                        a = a[..., 0]
                    arrs.append(a)
        if arrs and len({a.shape for a in arrs}) == 1 and arrs[0].ndim == 2:
            vol = our_dtype(np.stack(arrs))
            return {"shape_zyx": [int(v) for v in vol.shape], "dtype": str(vol.dtype),
                    "fnv1a": fnv1a_fast(np.ascontiguousarray(
                        vol.astype(vol.dtype.newbyteorder("<"), copy=False)))}
    except Exception:
        pass
    return None


def reference_in_child(path):
    try:
        r = subprocess.run([sys.executable, os.path.abspath(__file__), "--reference-one", path],
                           capture_output=True, text=True, timeout=30, preexec_fn=limit_child)
        if r.returncode == 0 and r.stdout.strip():
            return json.loads(r.stdout)
    except subprocess.TimeoutExpired:
        pass
    return None


def rereference():
    """Recomputes tifffile's reading of every file the manifest lists (after a change of
    the reference conventions), without regenerating the files."""
    from concurrent.futures import ThreadPoolExecutor
    with open(os.path.join(OUT, "manifest.json")) as f:
        doc = json.load(f)
    with ThreadPoolExecutor(4) as pool:
        refs = list(pool.map(lambda e: reference_in_child(os.path.join(OUT, e["path"])),
                             doc["files"]))
    for e, ref in zip(doc["files"], refs):
        e["reference"] = ref
    with open(os.path.join(OUT, "manifest.json"), "w") as f:
        json.dump(doc, f, indent=0)
        f.write("\n")
    print("%d references, %d with a tifffile reading"
          % (len(refs), sum(r is not None for r in refs)))


def add_found(src):
    """Copies the inputs of a libFuzzer run (a -merge=1 output folder) into fuzz/found/ under
    content names, and adds the new ones to the manifest with tifffile's reading."""
    import hashlib
    from concurrent.futures import ThreadPoolExecutor
    found_dir = os.path.join(OUT, "found")
    os.makedirs(found_dir, exist_ok=True)
    with open(os.path.join(OUT, "manifest.json")) as f:
        doc = json.load(f)
    listed = {e["path"] for e in doc["files"]}
    known = {hashlib.sha1(open(os.path.join(OUT, e["path"]), "rb").read()).hexdigest()
             for e in doc["files"]}
    new = []
    for n in sorted(os.listdir(src)):
        data = open(os.path.join(src, n), "rb").read()
        digest = hashlib.sha1(data).hexdigest()
        rel = "found/%s.tif" % digest[:16]
        if digest in known or rel in listed:
            continue
        known.add(digest)
        with open(os.path.join(OUT, rel), "wb") as f:
            f.write(data)
        new.append(rel)
    with ThreadPoolExecutor(4) as pool:
        refs = list(pool.map(lambda r: reference_in_child(os.path.join(OUT, r)), new))
    doc["files"] += [{"path": r, "reference": ref} for r, ref in zip(new, refs)]
    with open(os.path.join(OUT, "manifest.json"), "w") as f:
        json.dump(doc, f, indent=0)
        f.write("\n")
    print("%d new inputs added to found/, %d with a tifffile reading"
          % (len(new), sum(r is not None for r in refs)))


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--reference-one":
        print(json.dumps(reference(sys.argv[2])))
        return
    if len(sys.argv) == 2 and sys.argv[1] == "--rereference":
        rereference()
        return
    if len(sys.argv) == 3 and sys.argv[1] == "--add-found":
        add_found(sys.argv[2])
        return
    rng = random.Random(20261217)
    found_dir = os.path.join(OUT, "found")
    found = sorted(os.listdir(found_dir)) if os.path.isdir(found_dir) else []
    for n in os.listdir(OUT) if os.path.isdir(OUT) else []:
        p = os.path.join(OUT, n)
        if os.path.isfile(p):
            os.remove(p)
    os.makedirs(found_dir, exist_ok=True)
    files = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, data in sorted(make_seeds(tmp).items()):
            stem = name.split(".")[0]
            files[stem + ".tif"] = data
            for suffix, b in mutations(name, data, rng):
                files["%s__%s.tif" % (stem, suffix)] = b
    for n, b in files.items():
        with open(os.path.join(OUT, n), "wb") as f:
            f.write(b)
    entries = []
    for rel in sorted(files) + ["found/" + n for n in found]:
        ref = reference_in_child(os.path.join(OUT, rel))
        entries.append({"path": rel, "reference": ref})
    with open(os.path.join(OUT, "manifest.json"), "w") as f:
        json.dump({"generator": "datasets-scripts/make_fuzz_corpus.py", "files": entries}, f,
                  indent=0)
        f.write("\n")
    total = sum(len(b) for b in files.values())
    print("%d files (%d found by the fuzzer), %d bytes, %d with a tifffile reading"
          % (len(entries), len(found), total, sum(e["reference"] is not None for e in entries)))


if __name__ == "__main__":
    main()
