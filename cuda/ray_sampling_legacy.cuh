// Internal to lfc_cuda: the render kernel's per-pixel body as it was before the second
// tuning pass (docs/benchmarks.md, "Render kernel notes"): LFCamera fields and
// LFCamera::project (three divisions) per sample, texels read byte by byte, colours
// normalized per texel, the tile's candidate indices read from global memory. Kept only
// so that `lfcvr bench gpu` measures before and after side by side on the same card
// (RenderPrecision::ExactLegacy); it is not the reference and is not tested for
// agreement with it (its floats differ in the last bits from the current body's).
// Compiled once, in ray_sampling.cu (no FMA contraction, IEEE division).
#pragma once

#include <cstdint>

#include "vtklfc/core/lightfield/ray_sampling.h"

namespace lfc::cuda::legacy {

/// Reads L_k at f from the cache (resident full-resolution pages) or else the fallback.
struct TexelReader {
  const RaySamplingInputs* in;

  /// Colour of camera k's image at continuous coordinates `x` (inside the window). Returns
  /// true when the sample is missing at full resolution (read from the fallback).
  __device__ bool read(std::uint32_t k, const LFCamera& cam, const glm::vec2& x,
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

  __device__ glm::vec4 fetch(std::int32_t entry, std::uint32_t tx, std::uint32_t ty) const {
    if (entry < 0) return glm::vec4(0.f);  // EMPTY: resident, all zero
    return unpack_rgba8(in->table.texel(entry, tx, ty));
  }

  __device__ glm::vec4 fallback(std::uint32_t k, const glm::vec2& x) const {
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

/// The rays of pixel (x, y) as the README defines them, each read through `reader`.
template <class Reader>
__device__ inline PixelSample sample_pixel_with(const RaySamplingInputs& in, int x, int y,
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
__device__ inline PixelSample sample_pixel(const RaySamplingInputs& in, int x, int y) {
  const TexelReader reader{&in};
  return legacy::sample_pixel_with(in, x, y, reader);
}

}  // namespace lfc::cuda::legacy
