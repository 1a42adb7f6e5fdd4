#!/usr/bin/python3
"""Cross-checks `lfcvr ssim` against scikit-image on full-size slices of the shared test
stacks (and a 1280x720 frame made from them): blurred, noisy, next-slice and premultiplied
RGBA pairs, over black and over a grey-blue background, both accumulation precisions; the
frame SSIM and the object SSIM (the masked mean of skimage's full map over the object's
footprint, object_footprint / object_footprint_over of make_ssim_fixtures.py, as
`lfcvr ssim --object auto` picks them), with its pixel count exactly.

    /usr/bin/python3 datasets-scripts/ssim_crosscheck.py --lfcvr build/app/lfcvr \
        [--data /work/shared/data] [--tolerance 1e-4]

Prints one line per pair and the largest difference; exits 1 when any difference exceeds
the tolerance.

    /usr/bin/python3 datasets-scripts/ssim_crosscheck.py --report DIR [--tolerance 1e-4]

checks a report of `lfcvr report --save-frames` instead: every SSIM and object SSIM of its
frames.csv is recomputed with skimage from the saved frames (frames/<trace>/<method>/NNNN.png,
premultiplied RGBA as scored, against frames/<trace>/reference/NNNN.png, over black), and
every method's mean SSIM in summary.json from those; exits 1 on any difference above the
tolerance, on a frame without its saved images, or when nothing was checked. Images go to a temporary folder that is removed afterwards. The luminance
and the skimage call are those of make_ssim_fixtures.py.
"""
import argparse
import csv
import glob
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import scipy.ndimage as ndi
import tifffile
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_ssim_fixtures import (luminance, object_footprint,  # noqa: E402
                                object_footprint_over, object_ssim, premultiply, to_u8)
from skimage.metrics import structural_similarity  # noqa: E402


def slices(stacks):
    """(name, uint8 slice, uint8 next slice) from every stack."""
    em = sorted(glob.glob(os.path.join(stacks, "c_elegans_em_slices", "*.tif")))
    yield "c_elegans_em", tifffile.imread(em[10]), tifffile.imread(em[11])
    for name, z in [("xyz_calibrated_16bit__golgi_bfa.tif", 12), ("xyz_16bit__spots.tif", 8),
                    ("xyz_nuclear_envelope_drosophila.tif", 7)]:
        st = tifffile.imread(os.path.join(stacks, name))
        yield name.split(".")[0], to_u8(st[z]), to_u8(st[z + 1])
    bf = tifffile.imread(os.path.join(stacks, "TC_BF_cells.ome.tif"))
    yield "TC_BF_cells", to_u8(bf[0, 3]), to_u8(bf[0, 4])


def lfcvr_ssim(lfcvr, a, b, background, single):
    cmd = [lfcvr, "ssim", a, b, "--background",
           ",".join(repr(255.0 * c) for c in background)]
    if single:
        cmd.append("--single")
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.split("\n")
    # "ssim X" then "object_ssim Y over N of M interior pixels (...)"
    obj = out[1].split()
    assert obj[0] == "object_ssim", out[1]
    return float(out[0].split()[1]), float(obj[1]), int(obj[3])


def check_report(folder, tolerance):
    """Recomputes every SSIM of a report from its saved frames; 0 when all agree."""
    black = (0.0, 0.0, 0.0)
    worst, checked, missing = 0.0, 0, 0
    sums = {}  # (trace, method) -> [sum of skimage SSIM, frames]
    refs = {}
    with open(os.path.join(folder, "frames.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        trace, method, frame = row["trace"], row["method"], int(row["frame"])
        name = f"{frame:04d}.png"
        ref_path = os.path.join(folder, "frames", trace, "reference", name)
        img_path = ref_path if method == "vtk-full" else os.path.join(folder, "frames", trace, method, name)
        if not (os.path.exists(ref_path) and os.path.exists(img_path)):
            missing += 1
            print(f"{trace}/{method}/{name}: saved frame missing")
            continue
        if refs.get("trace") != trace:  # rows come trace by trace: one trace's references
            refs = {"trace": trace}
        if ref_path not in refs:
            refs[ref_path] = np.asarray(Image.open(ref_path).convert("RGBA"))
        ref = refs[ref_path]
        img = np.asarray(Image.open(img_path).convert("RGBA"))
        mean, smap = structural_similarity(luminance(img, black), luminance(ref, black),
                                           gaussian_weights=True, sigma=1.5,
                                           use_sample_covariance=False, data_range=255.0, full=True)
        obj, n = object_ssim(smap, object_footprint(img, ref))
        if not n:
            obj = mean
        diff = max(abs(float(row["ssim"]) - mean), abs(float(row["ssim_object"]) - obj))
        worst = max(worst, diff)
        checked += 1
        if diff > tolerance:
            print(f"{trace}/{method}/{name}: report {row['ssim']} / {row['ssim_object']}, skimage "
                  f"{mean:.9f} / {obj:.9f}  <-- exceeds tolerance")
        acc = sums.setdefault((trace, method), [0.0, 0])
        acc[0] += mean
        acc[1] += 1
    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    means = 0
    for t in summary["traces"]:
        for m in t["methods"]:
            if m["failed"] or (t["name"], m["id"]) not in sums:
                continue
            total, n = sums[(t["name"], m["id"])]
            diff = abs(m["mean_ssim"] - total / n)
            worst = max(worst, diff)
            means += 1
            if diff > tolerance:
                print(f"{t['name']}/{m['id']}: summary mean SSIM {m['mean_ssim']:.9f}, skimage "
                      f"{total / n:.9f}  <-- exceeds tolerance")
    print(f"report {folder}: {checked} frame SSIMs and {means} method means recomputed with skimage, "
          f"{missing} frames without saved images; largest |report - skimage| = {worst:.3e}")
    return 0 if checked and not missing and worst <= tolerance else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--report", help="check this report folder (lfcvr report --save-frames)")
    ap.add_argument("--lfcvr")
    ap.add_argument("--data", default="/work/shared/data")
    ap.add_argument("--tolerance", type=float, default=1e-4)
    args = ap.parse_args()
    if args.report:
        return check_report(args.report, args.tolerance)
    if not args.lfcvr:
        ap.error("--lfcvr is required (or --report DIR)")
    rng = np.random.default_rng(7)
    worst = 0.0
    failed = False  # an object pixel count differs
    with tempfile.TemporaryDirectory() as tmp:
        pairs = []
        for name, a, nxt in slices(os.path.join(args.data, "stacks")):
            blur = np.clip(np.round(ndi.gaussian_filter(a.astype(float), 1.5)), 0, 255).astype(np.uint8)
            noise = np.clip(np.round(a + rng.normal(0, 10, a.shape)), 0, 255).astype(np.uint8)
            for kind, b in [("blur", blur), ("noise", noise), ("next", nxt)]:
                pairs.append((f"{name}/{kind}", a, b))
            alpha_a = a
            alpha_b = nxt
            rgb_a = np.stack([a, blur, noise], axis=-1)
            rgb_b = np.stack([nxt, blur, a], axis=-1)
            pairs.append((f"{name}/rgba", premultiply(rgb_a, alpha_a), premultiply(rgb_b, alpha_b)))
        # A 1280x720 frame: the EM slice tiled, against its blurred copy.
        em = pairs[0][1]
        big = np.tile(em, (720 // em.shape[0] + 1, 1280 // em.shape[1] + 1))[:720, :1280]
        big_blur = np.clip(np.round(ndi.gaussian_filter(big.astype(float), 1.0)), 0, 255).astype(np.uint8)
        pairs.append(("1280x720/blur", big, big_blur))

        for i, (name, a, b) in enumerate(pairs):
            pa, pb = os.path.join(tmp, f"{i}_a.png"), os.path.join(tmp, f"{i}_b.png")
            Image.fromarray(a).save(pa)
            Image.fromarray(b).save(pb)
            ra = np.asarray(Image.open(pa).convert("RGBA"))
            rb = np.asarray(Image.open(pb).convert("RGBA"))
            for bg in [(0.0, 0.0, 0.0), (0.1, 0.2, 0.3)]:
                la, lb = luminance(ra, bg), luminance(rb, bg)
                ref, smap = structural_similarity(la, lb, gaussian_weights=True, sigma=1.5,
                                                  use_sample_covariance=False, data_range=255.0,
                                                  full=True)
                # As `lfcvr ssim --object auto`: from the colour for two opaque images.
                opaque = np.all(ra[..., 3] == 255) and np.all(rb[..., 3] == 255)
                fp = object_footprint_over(ra, rb, bg) if opaque else object_footprint(ra, rb)
                ref_obj, ref_n = object_ssim(smap, fp)
                if not ref_n:
                    ref_obj = ref  # no object in either image: lfcvr reports the frame SSIM
                for single in (False, True):
                    got, got_obj, got_n = lfcvr_ssim(args.lfcvr, pa, pb, bg, single)
                    diff = max(abs(got - ref), abs(got_obj - ref_obj))
                    worst = max(worst, diff)
                    bad = diff > args.tolerance or got_n != ref_n
                    failed = failed or got_n != ref_n
                    flag = "  <-- exceeds tolerance" if bad else ""
                    print(f"{name:42s} {a.shape[1]:4d}x{a.shape[0]:<4d} bg={bg} "
                          f"{'float ' if single else 'double'} skimage {ref:.9f} / object "
                          f"{ref_obj:.9f} ({ref_n} px) lfcvr {got:.9f} / {got_obj:.9f} "
                          f"({got_n} px) diff {diff:.2e}{flag}")
    print(f"largest |lfcvr - skimage| = {worst:.3e} over {len(pairs) * 4} comparisons")
    return 0 if worst <= args.tolerance and not failed else 1


if __name__ == "__main__":
    sys.exit(main())
