#!/usr/bin/python3
"""Reference facts about the shared test stacks, read independently with tifffile.

Writes tests/io/fixtures/zstack_reference.json: for every TIFF of <data>/stacks and
<data>/formats (and the slice folder stacks/c_elegans_em_slices), what lfc_io's z-stack
reader must report and return for channel 0 / time 0 / sample 0: shape, voxel type,
spacing and unit (micron where the unit is a length), flavour, container details, a few
dozen voxel values at fixed positions, and an FNV-1a checksum of the whole volume (C order,
little-endian bytes of the reader's voxel type). Multi-sample and multi-frame files get
extra checksums (sample 1, luminance, last time point) so the selection options are
checked too. Only facts about the files go into the repository, never the files.

Regenerate (Debian's python3 with numpy and tifffile, not a pyenv python):

    /usr/bin/python3 datasets-scripts/make_zstack_fixture.py [/work/shared/data]

Semantics that the reader documents, applied here independently of its code:
- ImageJ: x/y pixel size = 1/XResolution, YResolution in ImageDescription's unit=; z from
  spacing=, else 1 unit (ImageJ's default); planes ordered channel, slice, frame.
- OME-TIFF: PhysicalSizeX/Y/Z in their units (default micron); planes by DimensionOrder.
- Plain TIFF: spacing 1 pixel (resolution tags give no z).
- 1-bit samples read as 0/1 uint8, 12-bit as uint16; palette images as indices;
  min-is-white values as stored.
- luminance = round(0.299 R + 0.587 G + 0.114 B), halves rounded up.
"""
import json
import math
import os
import re
import resource
import subprocess
import sys

import numpy as np
import tifffile

DATA = sys.argv[1] if len(sys.argv) > 1 and not sys.argv[1].startswith("--") else "/work/shared/data"
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "io", "fixtures",
                   "zstack_reference.json")

MICRON = {"micron": 1.0, "microns": 1.0, "um": 1.0, "\u00b5m": 1.0, "\\u00b5m": 1.0,
          "nm": 1e-3, "mm": 1e3, "cm": 1e4, "m": 1e6, "inch": 25400.0}


def fnv1a(data: bytes) -> str:
    h = 1469598103934665603
    for b in data:
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return "%016x" % h


def fnv1a_fast(arr: np.ndarray) -> str:
    # FNV-1a is sequential; the volumes here are small enough for a plain loop.
    return fnv1a(arr.tobytes())


def natural_key(name):
    return [(0, int(t), len(t)) if t.isdigit() else (1, t.lower(), 0)
            for t in re.findall(r"\d+|\D+", name)]


def our_dtype(a: np.ndarray) -> np.ndarray:
    if a.dtype == np.bool_:
        return a.astype(np.uint8)
    if a.dtype == np.float64 or a.dtype == np.float16:
        return a.astype(np.float32)
    return a


def unpack_bits(page, fh) -> np.ndarray:
    """Samples of a bit depth that tifffile cannot decode without imagecodecs (12-bit)."""
    bits = page.bitspersample
    assert page.compression == 1 and page.samplesperpixel == 1 and not page.is_tiled
    width, height = page.imagewidth, page.imagelength
    row_bytes = (width * bits + 7) // 8
    raw = b""
    for off, cnt in zip(page.dataoffsets, page.databytecounts):
        fh.seek(off)
        raw += fh.read(cnt)
    rows = np.frombuffer(raw[: row_bytes * height], np.uint8).reshape(height, row_bytes)
    bitsarr = np.unpackbits(rows, axis=1)[:, : width * bits].reshape(height, width, bits)
    weights = (1 << np.arange(bits - 1, -1, -1)).astype(np.uint32)
    return (bitsarr.astype(np.uint32) * weights).sum(axis=2).astype(np.uint16)


def page_array(page, fh) -> np.ndarray:
    try:
        return page.asarray()
    except (ValueError, NotImplementedError):
        return unpack_bits(page, fh)


def luminance(rgb: np.ndarray) -> np.ndarray:
    v = 0.299 * rgb[..., 0].astype(np.float64) + 0.587 * rgb[..., 1] + 0.114 * rgb[..., 2]
    return np.floor(v + 0.5).astype(rgb.dtype)


def positions(shape, n=40):
    """Fixed voxel positions: the 8 corners, the centre, then an LCG sequence."""
    nz, ny, nx = shape
    pts = [(z, y, x) for z in (0, nz - 1) for y in (0, ny - 1) for x in (0, nx - 1)]
    pts.append((nz // 2, ny // 2, nx // 2))
    state = 12345
    while len(pts) < n:
        state = (state * 6364136223846793005 + 1442695040888963407) & 0xFFFFFFFFFFFFFFFF
        r = state >> 11
        pts.append((r % nz, (r // nz) % ny, (r // (nz * ny)) % nx))
    return pts


def to_micron(spacing, unit):
    key = (unit or "").strip()
    f = MICRON.get(key.lower()) if key.lower() in MICRON else MICRON.get(key)
    if f is None:
        if key in ("", "pixel", "pixels"):
            return [1.0, 1.0, 1.0], "pixel"
        return list(spacing), key
    return [s * f for s in spacing], "micron"


def rational(tag):
    n, d = tag.value
    return n / d if d else 0.0


def describe_file(path):
    """(volume zyx[,S] for c0/t0, extra volumes, facts) for one TIFF file."""
    facts = {}
    extra = {}
    with tifffile.TiffFile(path) as t:
        p0 = t.pages[0]
        facts["bigtiff"] = bool(t.is_bigtiff)
        facts["big_endian"] = t.byteorder == ">"
        facts["tiled"] = bool(p0.is_tiled)
        facts["samples_per_pixel"] = int(p0.samplesperpixel)
        facts["bits_per_sample"] = int(p0.bitspersample)
        comp = int(p0.compression)
        facts["compression"] = {1: "none", 5: "LZW", 8: "deflate", 32946: "deflate",
                                32773: "PackBits", 7: "JPEG"}.get(comp, str(comp))
        channels = frames = 1
        if t.is_ome:
            facts["flavour"] = "OME"
            s = t.series[0]
            arr = s.asarray()
            axes = s.axes
            xml = tifffile.xml2dict(t.ome_metadata)
            img = xml["OME"]["Image"]
            img = img[0] if isinstance(img, list) else img
            px = img["Pixels"]
            sp = [float(px.get("PhysicalSizeX", 0)), float(px.get("PhysicalSizeY", 0)),
                  float(px.get("PhysicalSizeZ", 0))]
            units = [px.get("PhysicalSizeXUnit", "\u00b5m"), px.get("PhysicalSizeYUnit", "\u00b5m"),
                     px.get("PhysicalSizeZUnit", "\u00b5m")]
            assert len(set(units)) == 1
            sp = [v if v > 0 else 1.0 for v in sp]
            facts["spacing"], facts["unit"] = to_micron(sp, units[0])
        elif t.is_imagej:
            facts["flavour"] = "ImageJ"
            s = t.series[0]
            arr = s.asarray()
            axes = s.axes
            ij = t.imagej_metadata
            unit = ij.get("unit", "")
            unit = unit.replace("\\u00B5", "\u00b5")
            sx = 1.0 / rational(p0.tags["XResolution"]) if "XResolution" in p0.tags else 1.0
            sy = 1.0 / rational(p0.tags["YResolution"]) if "YResolution" in p0.tags else 1.0
            sz = float(ij.get("spacing", 1.0))
            facts["spacing"], facts["unit"] = to_micron([sx, sy, sz], unit)
            if facts["unit"] == "pixel":
                facts["spacing"] = [sx, sy, sz]
        else:
            facts["flavour"] = "Plain"
            pages = [p for p in t.pages if not (getattr(p, "subfiletype", 0) & 1)]
            arr = np.stack([page_array(p, t.filehandle) for p in pages])
            axes = "Z" + ("YXS" if arr.ndim == 4 else "YX")
            facts["spacing"], facts["unit"] = [1.0, 1.0, 1.0], "pixel"
        # Normalise to T, C, Z, Y, X, S.
        axes = axes.replace("I", "Z").replace("Q", "Z")
        for ax in "TCZS":
            if ax not in axes:
                arr = arr[np.newaxis] if ax != "S" else arr[..., np.newaxis]
                axes = (ax + axes) if ax != "S" else (axes + ax)
        arr = np.transpose(arr, [axes.index(a) for a in "TCZYXS"])
        frames, channels = arr.shape[0], arr.shape[1]
        facts["channels"], facts["frames"] = int(channels), int(frames)
        vol = our_dtype(arr[0, 0, :, :, :, 0])
        if arr.shape[5] > 1:
            extra["sample1"] = our_dtype(arr[0, 0, :, :, :, 1])
            if arr.shape[5] >= 3:
                extra["luminance"] = luminance(our_dtype(arr[0, 0]))
        if frames > 1:
            extra["time_last"] = our_dtype(arr[frames - 1, 0, :, :, :, 0])
    return vol, extra, facts


def describe_folder(path):
    names = sorted((n for n in os.listdir(path) if not n.startswith(".")), key=natural_key)
    slices, facts = [], None
    for n in names:
        with tifffile.TiffFile(os.path.join(path, n)) as t:
            slices.append(our_dtype(page_array(t.pages[0], t.filehandle)))
            if facts is None:
                p0 = t.pages[0]
                facts = {"bigtiff": bool(t.is_bigtiff), "big_endian": t.byteorder == ">",
                         "tiled": bool(p0.is_tiled), "samples_per_pixel": int(p0.samplesperpixel),
                         "bits_per_sample": int(p0.bitspersample),
                         "compression": "none" if int(p0.compression) == 1 else str(int(p0.compression)),
                         "channels": 1, "frames": 1}
                if t.is_imagej:
                    facts["flavour"] = "ImageJ"
                    ij = t.imagej_metadata
                    sx = 1.0 / rational(p0.tags["XResolution"]) if "XResolution" in p0.tags else 1.0
                    sy = 1.0 / rational(p0.tags["YResolution"]) if "YResolution" in p0.tags else 1.0
                    facts["spacing"], facts["unit"] = to_micron([sx, sy, float(ij.get("spacing", 1.0))],
                                                                ij.get("unit", ""))
                    if facts["unit"] == "pixel":
                        facts["spacing"] = [sx, sy, float(ij.get("spacing", 1.0))]
                else:
                    facts["flavour"] = "Plain"
                    facts["spacing"], facts["unit"] = [1.0, 1.0, 1.0], "pixel"
    facts["files"] = names
    return np.stack(slices), {}, facts


def entry(rel, vol, extra, facts):
    e = {"path": rel}
    e.update(facts)
    e["shape_zyx"] = [int(v) for v in vol.shape]
    e["dtype"] = {"uint8": "uint8", "int8": "int8", "uint16": "uint16", "int16": "int16",
                  "uint32": "uint32", "int32": "int32", "float32": "float32"}[str(vol.dtype)]
    le = vol.astype(vol.dtype.newbyteorder("<"), copy=False)
    e["fnv1a"] = fnv1a_fast(np.ascontiguousarray(le))
    e["min"] = float(vol.min())
    e["max"] = float(vol.max())
    e["values"] = [[int(z), int(y), int(x), float(vol[z, y, x])] for z, y, x in positions(vol.shape)]
    for k, v in extra.items():
        e[k + "_fnv1a"] = fnv1a_fast(np.ascontiguousarray(v.astype(v.dtype.newbyteorder("<"), copy=False)))
    return e


def reference_for_bad(path):
    """An independent reading of a hostile file, or None: tifffile first (pages of the main
    chain, as far as it reads them), else Pillow (libtiff-backed, for the codecs tifffile
    lacks here). Returns (reader name, volume zyx of sample 0)."""
    import logging
    import warnings
    logging.disable(logging.CRITICAL)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with tifffile.TiffFile(path) as t:
                pages = [p for p in t.pages if not (getattr(p, "subfiletype", 0) & 1)]
                arrs = [page_array(p, t.filehandle) for p in pages]
        if arrs and len({a.shape for a in arrs}) == 1:
            vol = np.stack(arrs)
            if vol.ndim == 4:
                vol = vol[..., 0]
            return "tifffile", our_dtype(vol)
    except Exception:
        pass
    try:
        from PIL import Image, ImageSequence
        with Image.open(path) as im:
            frames = []
            for fr in ImageSequence.Iterator(im):
                a = np.array(fr)
                if fr.mode == "1" and im.tag_v2.get(262, 1) == 0:
                    a = ~a  # Pillow inverts min-is-white bilevel; the reader keeps raw values
                frames.append(a)
        if frames and len({a.shape for a in frames}) == 1:
            vol = np.stack(frames)
            if vol.ndim == 4:
                vol = vol[..., 0]
            return "pillow", our_dtype(vol)
    except Exception:
        pass
    return None, None


def limit_child():
    resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))


def reference_one(path):
    who, vol = reference_for_bad(path)
    e = {"reference": who}
    if vol is not None:
        e["shape_zyx"] = [int(v) for v in vol.shape]
        e["dtype"] = str(vol.dtype)
        e["fnv1a"] = fnv1a_fast(np.ascontiguousarray(vol.astype(vol.dtype.newbyteorder("<"), copy=False)))
    print(json.dumps(e))


def bad_entries():
    out = []
    root = os.path.join(DATA, "bad")
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames.sort()
        for n in sorted(filenames):
            if n.endswith((".md", ".head")) or n in ("LICENSE", "COPYRIGHT"):
                continue
            rel = os.path.relpath(os.path.join(dirpath, n), DATA)
            e = {"path": rel, "reference": None}
            # Hostile files can make the reference readers allocate without bound or spin:
            # each is read in a child process under a 2 GB address-space limit and a timeout.
            try:
                r = subprocess.run([sys.executable, os.path.abspath(__file__), "--reference-one",
                                    os.path.join(DATA, rel)], capture_output=True, text=True,
                                   timeout=30, preexec_fn=limit_child)
                if r.returncode == 0 and r.stdout.strip():
                    e.update(json.loads(r.stdout))
            except subprocess.TimeoutExpired:
                e["reference_note"] = "reference readers timed out"
            out.append(e)
            print(rel, e.get("reference"), e.get("shape_zyx"), file=sys.stderr)
    return out


def main():
    entries = []
    for sub in ("stacks", "formats"):
        root = os.path.join(DATA, sub)
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames.sort()
            rel_dir = os.path.relpath(dirpath, DATA)
            if os.path.basename(dirpath) == "c_elegans_em_slices":
                vol, extra, facts = describe_folder(dirpath)
                entries.append(entry(rel_dir, vol, extra, facts))
                dirnames[:] = []
                continue
            for n in sorted(filenames):
                if not n.lower().endswith((".tif", ".tiff")):
                    continue
                rel = os.path.join(rel_dir, n)
                vol, extra, facts = describe_file(os.path.join(DATA, rel))
                entries.append(entry(rel, vol, extra, facts))
                print(rel, entries[-1]["shape_zyx"], entries[-1]["dtype"], entries[-1]["spacing"],
                      entries[-1]["unit"], file=sys.stderr)
    doc = {"generator": "datasets-scripts/make_zstack_fixture.py",
           "tifffile": tifffile.__version__, "numpy": np.__version__,
           "checksum": "FNV-1a 64 over the C-order little-endian voxel bytes (z, y, x)",
           "files": entries,
           "bad": bad_entries()}
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as f:
        json.dump(doc, f, indent=1, sort_keys=False)
        f.write("\n")
    print("wrote", os.path.normpath(OUT), len(entries), "entries", file=sys.stderr)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--reference-one":
        reference_one(sys.argv[2])
    else:
        main()
