#!/usr/bin/python3
"""Builds the SSIM cross-check fixtures: small PNG pairs cut from the shared test stacks
(plus a few synthetic stress cases) and skimage's SSIM of each pair, in ssim_skimage.json.

Run with Debian's python (numpy, tifffile, scikit-image, Pillow):
    /usr/bin/python3 datasets-scripts/make_ssim_fixtures.py [--data /work/shared/data]
        [--out tests/io/fixtures/ssim]

Luminance is computed exactly as lfc::luminance does: the PNG's RGBA is taken as
premultiplied, composited over the background (RGB in 0..1, scaled to 0..255):
colour = rgb + (255 - alpha) / 255 * background, then Rec. 601 luma
0.299 R + 0.587 G + 0.114 B, in float64. The reference is
skimage.metrics.structural_similarity(la, lb, gaussian_weights=True, sigma=1.5,
use_sample_covariance=False, data_range=D, full=True). The object SSIM is the mean of
that full map over the object's footprint (object_footprint below: alpha > 0 in either
image, dilated by the 11 x 11 window) within the interior that skimage's mean covers.
Deterministic: the noise comes from a seeded generator, so rerunning rewrites the same files.
"""
import argparse
import json
import os

import numpy as np
import scipy.ndimage as ndi
import skimage
import tifffile
from PIL import Image
from skimage.metrics import structural_similarity

LUMA = (0.299, 0.587, 0.114)


def to_u8(img, lo_pct=0.5, hi_pct=99.5):
    """Percentile contrast stretch to uint8 (how a viewer's transfer function would)."""
    img = img.astype(np.float64)
    lo, hi = np.percentile(img, [lo_pct, hi_pct])
    return np.clip(np.round((img - lo) / max(hi - lo, 1e-9) * 255.0), 0, 255).astype(np.uint8)


def luminance(rgba, background):
    rgba = rgba.astype(np.float64)
    t = (255.0 - rgba[..., 3]) / 255.0
    bg = np.asarray(background, dtype=np.float64) * 255.0
    rgb = rgba[..., :3] + t[..., None] * bg
    return LUMA[0] * rgb[..., 0] + LUMA[1] * rgb[..., 1] + LUMA[2] * rgb[..., 2]


def object_footprint(rgba_a, rgba_b, radius=5):
    """Pixels whose (2 radius + 1)^2 window, clipped to the image, holds a pixel with
    alpha > 0 in either image: the object dilated by the SSIM window radius."""
    obj = (rgba_a[..., 3] > 0) | (rgba_b[..., 3] > 0)
    return ndi.maximum_filter(obj.astype(np.uint8), size=2 * radius + 1, mode="constant",
                              cval=0) > 0


def object_footprint_over(rgba_a, rgba_b, background, radius=5):
    """For images already composited over `background` (opaque PNGs): the object is where
    either image's RGB differs from the background by more than one 8-bit step in some
    channel (as lfc's ssim_object_footprint_over), dilated as above."""
    bg = np.asarray(background, dtype=np.float32).astype(np.float64) * 255.0
    obj = (np.any(np.abs(rgba_a[..., :3] - bg) > 1.0, axis=-1)
           | np.any(np.abs(rgba_b[..., :3] - bg) > 1.0, axis=-1))
    return ndi.maximum_filter(obj.astype(np.uint8), size=2 * radius + 1, mode="constant",
                              cval=0) > 0


def over_background(rgba, background):
    """Premultiplied RGBA8 composited over an opaque background (0..1), rounded."""
    t = (255.0 - rgba[..., 3:4].astype(np.float64)) / 255.0
    rgb = rgba[..., :3].astype(np.float64) + t * np.asarray(background) * 255.0
    alpha = np.full(rgba.shape[:2] + (1,), 255.0)
    return np.clip(np.round(np.concatenate([rgb, alpha], axis=-1)), 0, 255).astype(np.uint8)


def object_ssim(smap, footprint, radius=5):
    """Mean of skimage's full SSIM map over the footprint inside the interior (skimage's
    mean crops `radius` pixels from every border); (mean, pixel count)."""
    inner = (slice(radius, -radius), slice(radius, -radius))
    sel = footprint[inner]
    n = int(sel.sum())
    return (float(smap[inner][sel].mean()) if n else None), n


def as_rgba(img):
    if img.ndim == 2:
        img = np.stack([img, img, img, np.full_like(img, 255)], axis=-1)
    return img


def save_png(path, img):
    if img.ndim == 2:
        Image.fromarray(img, mode="L").save(path, optimize=True)
    else:
        Image.fromarray(img, mode="RGBA").save(path, optimize=True)


def premultiply(rgb, alpha):
    """Premultiplied RGBA8 from straight uint8 colour and alpha, rounded."""
    p = np.round(rgb.astype(np.float64) * alpha[..., None].astype(np.float64) / 255.0)
    return np.concatenate([p.astype(np.uint8), alpha[..., None]], axis=-1)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", default="/work/shared/data")
    ap.add_argument("--out", default=os.path.join(here, "..", "tests", "io", "fixtures", "ssim"))
    args = ap.parse_args()
    stacks = os.path.join(args.data, "stacks")
    os.makedirs(args.out, exist_ok=True)
    rng = np.random.default_rng(20240611)

    em = tifffile.imread(os.path.join(stacks, "c_elegans_em_slices", "c_elegans_em_z0010.tif"))
    em_next = tifffile.imread(os.path.join(stacks, "c_elegans_em_slices", "c_elegans_em_z0011.tif"))
    golgi = tifffile.imread(os.path.join(stacks, "xyz_calibrated_16bit__golgi_bfa.tif"))
    envelope = tifffile.imread(os.path.join(stacks, "xyz_nuclear_envelope_drosophila.tif"))
    spots = tifffile.imread(os.path.join(stacks, "xyz_16bit__spots.tif"))

    em_crop = em[60:156, 80:176]                      # 96 x 96, uint8
    em_next_crop = em_next[60:156, 80:176]
    golgi_a = to_u8(golgi[12, 20:100, 30:119])       # 80 x 89 (odd width)
    golgi_b = to_u8(golgi[13, 20:100, 30:119])
    env = envelope[7, 40:140, 60:180]                 # 100 x 120, uint8
    spot_a = to_u8(spots[8])                          # 88 x 89
    spot_b = to_u8(spots[9])

    blurred = np.clip(np.round(ndi.gaussian_filter(em_crop.astype(np.float64), 1.2)), 0, 255)
    noisy = np.clip(np.round(em_crop + rng.normal(0.0, 12.0, em_crop.shape)), 0, 255)
    shifted = np.roll(env, (1, 2), axis=(0, 1))
    # Bright, nearly flat images: the hardest case for float window sums (large means,
    # tiny variances compared with C2).
    bright_a = np.clip(np.round(240 + rng.normal(0, 1.5, (64, 72))), 0, 255).astype(np.uint8)
    bright_b = np.clip(np.round(bright_a + rng.normal(0, 1.0, bright_a.shape)), 0, 255)
    # Premultiplied RGBA renders: colour from two stacks, alpha from intensity, as a
    # volume renderer would give, composited over a non-black background.
    rgb_a = np.stack([golgi_a, spot_a[:80, :89], env[:80, :89]], axis=-1)
    rgb_b = np.stack([golgi_b, spot_b[:80, :89], env[1:81, 1:90]], axis=-1)
    alpha_a = np.clip(np.round(0.6 * golgi_a + 0.4 * env[:80, :89]), 0, 255).astype(np.uint8)
    alpha_b = np.clip(np.round(0.6 * golgi_b + 0.4 * env[1:81, 1:90]), 0, 255).astype(np.uint8)
    rgba_a = premultiply(rgb_a, alpha_a)
    rgba_b = premultiply(rgb_b, alpha_b)
    small_a = em_crop[:11, :11]
    small_b = blurred[:11, :11]
    thin_a = em_crop[20:32, 3:20]                     # 12 x 17
    thin_b = noisy[20:32, 3:20]
    # A small object on a transparent background, as a rendering of golgi is (3 % of the
    # pixels have alpha > 0): the frame SSIM is mostly background, the object SSIM is not.
    golgi_full_a, golgi_full_b = to_u8(golgi[12]), to_u8(golgi[13])
    sparse = []
    for g in (golgi_full_a, golgi_full_b):
        alpha = np.where(g > 30, g, 0).astype(np.uint8)
        rgb = np.stack([g, np.round(0.8 * g), np.round(0.5 * g)], axis=-1).astype(np.uint8)
        sparse.append(premultiply(rgb, alpha))

    images = {
        "em.png": em_crop, "em_next.png": em_next_crop, "em_blur.png": blurred,
        "em_noise.png": noisy, "golgi_z12.png": golgi_a, "golgi_z13.png": golgi_b,
        "envelope.png": env, "envelope_shift.png": shifted, "bright_a.png": bright_a,
        "bright_b.png": bright_b, "render_a.png": rgba_a, "render_b.png": rgba_b,
        "em_11x11.png": small_a, "em_blur_11x11.png": small_b, "em_12x17.png": thin_a,
        "em_noise_12x17.png": thin_b, "golgi_sparse_z12.png": sparse[0],
        "golgi_sparse_z13.png": sparse[1],
        # The same pair as opaque PNGs (composited over grey-blue, as lfcvr writes them).
        "golgi_opaque_z12.png": over_background(sparse[0], (0.1, 0.2, 0.3)),
        "golgi_opaque_z13.png": over_background(sparse[1], (0.1, 0.2, 0.3)),
    }
    pixels = {}
    for name, img in images.items():
        img = np.asarray(img).astype(np.uint8)
        save_png(os.path.join(args.out, name), img)
        pixels[name] = as_rgba(np.asarray(Image.open(os.path.join(args.out, name)).convert("RGBA")))
        assert np.array_equal(pixels[name], as_rgba(img)), name

    black, grey_blue = (0.0, 0.0, 0.0), (0.1, 0.2, 0.3)
    cases = [
        ("em_vs_blur", "em.png", "em_blur.png", black, 255.0),
        ("em_vs_noise", "em.png", "em_noise.png", black, 255.0),
        ("em_vs_next_slice", "em.png", "em_next.png", black, 255.0),
        ("em_vs_blur_range100", "em.png", "em_blur.png", black, 100.0),
        ("golgi_z12_vs_z13", "golgi_z12.png", "golgi_z13.png", black, 255.0),
        ("envelope_vs_shift", "envelope.png", "envelope_shift.png", black, 255.0),
        ("bright_flat", "bright_a.png", "bright_b.png", black, 255.0),
        ("render_over_black", "render_a.png", "render_b.png", black, 255.0),
        ("render_over_grey_blue", "render_a.png", "render_b.png", grey_blue, 255.0),
        ("smallest_11x11", "em_11x11.png", "em_blur_11x11.png", black, 255.0),
        ("thin_12x17", "em_12x17.png", "em_noise_12x17.png", black, 255.0),
        # Appended last so that the random map samples of the cases above stay the same.
        ("small_object_over_black", "golgi_sparse_z12.png", "golgi_sparse_z13.png", black,
         255.0),
        ("small_object_over_grey_blue", "golgi_sparse_z12.png", "golgi_sparse_z13.png",
         grey_blue, 255.0),
        # Opaque: the object is where the colour differs from the background.
        ("small_object_opaque", "golgi_opaque_z12.png", "golgi_opaque_z13.png", grey_blue,
         255.0),
    ]
    out_cases = []
    for name, fa, fb, bg, data_range in cases:
        # Footprint as `lfcvr ssim --object auto` takes it: from the colour for two opaque
        # images, else from alpha.
        by_colour = bool(np.all(pixels[fa][..., 3] == 255) and np.all(pixels[fb][..., 3] == 255)
                         and name.endswith("_opaque"))
        la, lb = luminance(pixels[fa], bg), luminance(pixels[fb], bg)
        mean, smap = structural_similarity(la, lb, gaussian_weights=True, sigma=1.5,
                                           use_sample_covariance=False,
                                           data_range=data_range, full=True)
        h, w = la.shape
        fp = (object_footprint_over(pixels[fa], pixels[fb], bg) if by_colour
              else object_footprint(pixels[fa], pixels[fb]))
        obj_mean, obj_pixels = object_ssim(smap, fp)
        picks = [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1), (5, 5), (w // 2, h // 2),
                 (1, h // 3), (w - 2, 2 * h // 3)]
        picks += [(int(rng.integers(w)), int(rng.integers(h))) for _ in range(4)]
        out_cases.append({
            "name": name, "a": fa, "b": fb, "background": list(bg), "data_range": data_range,
            "width": w, "height": h, "mean": float(mean),
            "object_mean": obj_mean if obj_pixels else float(mean), "object_pixels": obj_pixels,
            "object_footprint": "background" if by_colour else "alpha",
            "map_samples": [[x, y, float(smap[y, x])] for x, y in picks],
        })
        print(f"{name:28s} {w:4d}x{h:<4d} skimage SSIM {mean:.9f}, object {out_cases[-1]['object_mean']:.9f}"
              f" over {obj_pixels} px")
    doc = {
        "generator": "datasets-scripts/make_ssim_fixtures.py",
        "skimage_version": skimage.__version__,
        "reference": "skimage.metrics.structural_similarity(la, lb, gaussian_weights=True, "
                     "sigma=1.5, use_sample_covariance=False, data_range=D, full=True)",
        "luminance": "Rec. 601 luma of premultiplied RGBA composited over background "
                     "(background RGB in 0..1 times 255)",
        "object": "object_mean: mean of the full map over the interior pixels whose 11x11 "
                  "window holds alpha > 0 in either image (object_footprint alpha), or a "
                  "colour other than the background (object_footprint background; opaque "
                  "images) (object_pixels of them)",
        "cases": out_cases,
    }
    with open(os.path.join(args.out, "ssim_skimage.json"), "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
