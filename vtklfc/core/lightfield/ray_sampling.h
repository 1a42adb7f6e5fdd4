// Ray sampling (README "Ray sampling", DESIGN.md §3): the colour, missing ray contribution
// and level of detail of one pixel of the rendering camera, read from the resident
// full-resolution pages or else the fallback light field. One header-only function per
// pixel; the CPU launcher (ray_sampling_cpu.h) and the CUDA kernels only loop over pixels.
#pragma once

#include <cmath>
#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "vtklfc/core/host_device.h"
#include "vtklfc/core/lightfield/fallback_view.h"
#include "vtklfc/core/lightfield/lf_camera.h"
#include "vtklfc/core/lightfield/page_grid.h"
#include "vtklfc/core/lightfield/page_table.h"
#include "vtklfc/core/lightfield/render_params.h"
#include "vtklfc/core/lightfield/surface.h"
#include "vtklfc/core/lightfield/tile_candidates.h"

namespace lfc {

/// Per-pixel level of detail the light field achieved (for the compositor).
enum PixelLod : std::uint8_t {
  kLodNone = 0,      ///< some ray needed a missing page and there is no fallback
  kLodFallback = 1,  ///< some ray was read from the fallback light field
  kLodFull = 2,  ///< every ray read full resolution (or the pixel has no rays: known transparent)
};

/// Everything per-pixel code reads; all flat views.
struct RaySamplingInputs {
  SurfaceU surface;
  LFCameraArrayView cameras;
  PageGridView grid;
  PageTableView table;
  FallbackView fallback;
  TileCandidatesView tiles;
  RenderParams params;
};

struct PixelSample {
  glm::vec4 rgba{0.f};   ///< premultiplied, [0, 1]
  float weight = 0.f;    ///< sum of the contributing rays' weights (0: no rays)
  float required = 0.f;  ///< ... of those that read texels (inside a camera window)
  float missing = 0.f;   ///< ... of those whose full-resolution page was missing
  std::uint8_t lod = kLodFull;
};

/// Bilinear taps for continuous image coordinates (texel centres at +0.5), clamped to
/// the edge of a w x h image.
struct BilinearTaps {
  std::uint32_t x0, x1, y0, y1;
  float fx, fy;
};
LFC_HOST_DEVICE inline BilinearTaps bilinear_taps(float x, float y, std::uint32_t w,
                                                  std::uint32_t h) {
  BilinearTaps t;
  const float gx = x - 0.5f, gy = y - 0.5f;
  const float flx = floorf(gx), fly = floorf(gy);
  t.fx = gx - flx;
  t.fy = gy - fly;
  const int ix = int(flx), iy = int(fly);
  const int wm = int(w) - 1, hm = int(h) - 1;
  t.x0 = std::uint32_t(ix < 0 ? 0 : (ix > wm ? wm : ix));
  t.x1 = std::uint32_t(ix + 1 < 0 ? 0 : (ix + 1 > wm ? wm : ix + 1));
  t.y0 = std::uint32_t(iy < 0 ? 0 : (iy > hm ? hm : iy));
  t.y1 = std::uint32_t(iy + 1 < 0 ? 0 : (iy + 1 > hm ? hm : iy + 1));
  return t;
}

LFC_HOST_DEVICE inline glm::vec4 unpack_rgba8(const std::uint8_t* t) {
  return glm::vec4(float(t[0]), float(t[1]), float(t[2]), float(t[3])) * (1.f / 255.f);
}

LFC_HOST_DEVICE inline glm::vec4 bilerp(const glm::vec4& a, const glm::vec4& b, const glm::vec4& c,
                                        const glm::vec4& d, float fx, float fy) {
  return (a * (1.f - fx) + b * fx) * (1.f - fy) + (c * (1.f - fx) + d * fx) * fy;
}

/// Reads L_k at f from the cache (resident full-resolution pages) or else the fallback.
struct TexelReader {
  const RaySamplingInputs* in;

  /// Colour of camera k's image at continuous coordinates `x` (inside the window). Returns
  /// true when the sample is missing at full resolution (read from the fallback).
  LFC_HOST_DEVICE bool read(std::uint32_t k, const LFCamera& cam, const glm::vec2& x,
                            glm::vec4& colour) const {
    const BilinearTaps t = bilinear_taps(x.x, x.y, cam.width, cam.height);
    const PageGridView& g = in->grid;
    const PageTableView& tab = in->table;
    const std::int32_t e00 = tab.entry(g.page_of_texel(k, t.x0, t.y0));
    const std::int32_t e10 = tab.entry(g.page_of_texel(k, t.x1, t.y0));
    const std::int32_t e01 = tab.entry(g.page_of_texel(k, t.x0, t.y1));
    const std::int32_t e11 = tab.entry(g.page_of_texel(k, t.x1, t.y1));
    if (e00 == kNotResident || e10 == kNotResident || e01 == kNotResident || e11 == kNotResident) {
      colour = fallback(k, x);
      return true;
    }
    const std::uint32_t p = g.page_size;
    const glm::vec4 c00 = fetch(e00, t.x0 % p, t.y0 % p);
    const glm::vec4 c10 = fetch(e10, t.x1 % p, t.y0 % p);
    const glm::vec4 c01 = fetch(e01, t.x0 % p, t.y1 % p);
    const glm::vec4 c11 = fetch(e11, t.x1 % p, t.y1 % p);
    colour = bilerp(c00, c10, c01, c11, t.fx, t.fy);
    return false;
  }

  LFC_HOST_DEVICE glm::vec4 fetch(std::int32_t entry, std::uint32_t tx, std::uint32_t ty) const {
    if (entry < 0) return glm::vec4(0.f);  // EMPTY: resident, all zero
    return unpack_rgba8(in->table.texel(entry, tx, ty));
  }

  LFC_HOST_DEVICE glm::vec4 fallback(std::uint32_t k, const glm::vec2& x) const {
    const FallbackView& fb = in->fallback;
    if (!fb.available()) return glm::vec4(0.f);
    const FallbackImageInfo& im = fb.images[k];
    const float s = 1.f / float(fb.factor);
    const BilinearTaps t = bilinear_taps(x.x * s, x.y * s, im.width, im.height);
    return bilerp(unpack_rgba8(fb.texel(k, t.x0, t.y0)), unpack_rgba8(fb.texel(k, t.x1, t.y0)),
                  unpack_rgba8(fb.texel(k, t.x0, t.y1)), unpack_rgba8(fb.texel(k, t.x1, t.y1)),
                  t.fx, t.fy);
  }
};

/// Instead of reading texels, sets pages_read[page] = 1 for every page whose residency a
/// sample queries (the ground truth for page testing). Not thread-safe.
struct PageReadRecorder {
  const RaySamplingInputs* in;
  std::uint8_t* pages_read;

  LFC_HOST_DEVICE bool read(std::uint32_t k, const LFCamera& cam, const glm::vec2& x,
                            glm::vec4& colour) const {
    const BilinearTaps t = bilinear_taps(x.x, x.y, cam.width, cam.height);
    const PageGridView& g = in->grid;
    pages_read[g.page_of_texel(k, t.x0, t.y0)] = 1;
    pages_read[g.page_of_texel(k, t.x1, t.y0)] = 1;
    pages_read[g.page_of_texel(k, t.x0, t.y1)] = 1;
    pages_read[g.page_of_texel(k, t.x1, t.y1)] = 1;
    colour = glm::vec4(0.f);
    return false;
  }
};

/// The rays of pixel (x, y) as the README defines them, each read through `reader`.
template <class Reader>
LFC_HOST_DEVICE inline PixelSample sample_pixel_with(const RaySamplingInputs& in, int x, int y,
                                                     const Reader& reader) {
  PixelSample out;
  const PinholeCamera& cam = in.params.camera;
  const glm::vec3 d = cam.pixel_direction(x, y);
  // 1. The focal plane: depth t_F along the view axis (d has unit forward component).
  const glm::vec3 f = cam.eye + in.params.focal_depth * d;
  // 2. p_i on U.
  const glm::vec3 dn = glm::normalize(d);
  float t = 0.f;
  if (!in.surface.intersect(cam.eye, dn, t)) return out;  // no rays: known transparent
  const glm::vec3 p = cam.eye + t * dn;
  // 3. Candidates of the pixel's tile; tent weights within r, else the nearest alone.
  const std::uint32_t tile = in.tiles.tile_of(x, y);
  const std::uint32_t* cand = in.tiles.cameras + in.tiles.offsets[tile];
  const std::uint32_t n = in.tiles.offsets[tile + 1] - in.tiles.offsets[tile];
  const float r = in.params.aperture_radius;
  glm::vec4 acc(0.f);
  float wsum = 0.f, wreq = 0.f, wmiss = 0.f;
  // 4. One contributing camera: proj_k(f), transparent outside its window or behind it.
  auto contribute = [&](std::uint32_t k, float w) {
    const LFCamera& c = in.cameras[k];
    glm::vec2 xi;
    wsum += w;
    if (!c.project(f, xi) || !c.inside(xi)) return;  // known transparent: needs no page
    wreq += w;
    glm::vec4 colour;
    if (reader.read(k, c, xi, colour)) wmiss += w;
    acc += w * colour;
  };
  if (r > 0.f) {
    const float r2 = r * r, inv_r = 1.f / r;
    for (std::uint32_t i = 0; i < n; ++i) {
      const glm::vec3 v = in.cameras[cand[i]].centre - p;
      const float d2 = glm::dot(v, v);
      if (d2 < r2) {
        const float w = 1.f - sqrtf(d2) * inv_r;
        if (w > 0.f) contribute(cand[i], w);
      }
    }
  }
  if (!(wsum > 0.f)) {
    std::uint32_t best = 0;
    float best2 = 0.f;
    bool found = false;
    for (std::uint32_t i = 0; i < n; ++i) {
      const glm::vec3 v = in.cameras[cand[i]].centre - p;
      const float d2 = glm::dot(v, v);
      if (!found || d2 < best2) {
        found = true;
        best2 = d2;
        best = cand[i];
      }
    }
    if (!found) return out;  // cannot happen for a tile whose region has rays
    contribute(best, 1.f);
  }
  // 5. Normalized premultiplied colour, missing contribution, level of detail.
  out.rgba = acc / wsum;
  out.weight = wsum;
  out.required = wreq;
  out.missing = wmiss;
  out.lod = wmiss > 0.f ? (in.fallback.available() ? kLodFallback : kLodNone) : kLodFull;
  return out;
}

/// Ray sampling of pixel (x, y) from the cache and the fallback light field.
LFC_HOST_DEVICE inline PixelSample sample_pixel(const RaySamplingInputs& in, int x, int y) {
  const TexelReader reader{&in};
  return sample_pixel_with(in, x, y, reader);
}

}  // namespace lfc
