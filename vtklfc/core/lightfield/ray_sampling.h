// Ray sampling (README "Ray sampling", DESIGN.md §3): the colour, missing ray contribution
// and level of detail of one pixel of the rendering camera, read from the resident
// full-resolution pages or else the fallback light field. One header-only body per pixel
// (PixelRays: begin, one step per candidate camera, finish); the CPU launcher
// (ray_sampling_cpu.h) and the CUDA kernels only loop over pixels and hand it the
// candidates (the CUDA render kernel from shared memory, the same records).
//
// Cost per candidate sample (what the CUDA kernel is bound by, docs/benchmarks.md): the
// projection is the frame's homography (SampleCamera, one reciprocal), page coordinates
// use a shift when P is a power of two and one division per axis otherwise, a texel is one
// 32-bit load, bilinear weights act on byte values (the 1/255 is applied once per pixel).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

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

/// a * b + c rounded once: the same float on the host (std::fma, correctly rounded) and the
/// device (FFMA, even where contraction is off), so the body may use it and stay the
/// reference bit for bit.
LFC_HOST_DEVICE inline float fma_f(float a, float b, float c) {
#if LFC_GPU_CODE
  return __fmaf_rn(a, b, c);
#else
  return std::fma(a, b, c);
#endif
}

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
  /// Depth slabs per camera (LightField::slab_count): candidate k's sample composites its
  /// images k, k + N, ... (N = cameras.count / slabs) front to back.
  std::uint32_t slabs = 1;
};

struct PixelSample {
  glm::vec4 rgba{0.f};   ///< premultiplied, [0, 1]
  float weight = 0.f;    ///< sum of the contributing rays' weights (0: no rays)
  float required = 0.f;  ///< ... of those that read texels (inside a camera window)
  float missing = 0.f;   ///< ... of those whose full-resolution page was missing
  std::uint8_t lod = kLodFull;
  /// Disagreement of the pixel's samples: the weighted standard deviation of their
  /// luminance (0.299 r + 0.587 g + 0.114 b of the premultiplied colour), byte units. Where
  /// the candidates disagree their registration failed (translucent layers at several
  /// depths, README "Sample spread"): the compositor trusts the preview more there.
  float spread = 0.f;
};

/// Spread (byte units) from which a pixel counts as uncertain (LightFieldFrame, the
/// compositor's default blend start): 1 % of full scale.
constexpr float kUncertainSpread = 2.55f;

/// The spread as a byte (LightFieldFrame::spread), rounded, at most 255.
LFC_HOST_DEVICE inline std::uint8_t spread_code(float spread) {
  const float c = spread > 0.f ? (spread < 255.f ? spread : 255.f) : 0.f;
  return std::uint8_t(c + 0.5f);
}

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

LFC_HOST_DEVICE inline glm::vec4 bilerp(const glm::vec4& a, const glm::vec4& b, const glm::vec4& c,
                                        const glm::vec4& d, float fx, float fy) {
  return (a * (1.f - fx) + b * fx) * (1.f - fy) + (c * (1.f - fx) + d * fx) * fy;
}

/// One RGBA8 texel as a 32-bit word (byte 0 = R in the low bits; texels are 4-byte aligned).
LFC_HOST_DEVICE inline std::uint32_t load_rgba8(const std::uint8_t* t) {
#if LFC_GPU_CODE
  return *reinterpret_cast<const std::uint32_t*>(t);
#else
  std::uint32_t v;
  std::memcpy(&v, t, 4);
  return v;
#endif
}

/// The four channels of a texel word as floats 0..255. On the device each channel is one
/// byte permute into the mantissa of 2^23 and one subtraction (exact), avoiding the
/// conversion unit; the values equal the host's float(byte).
LFC_HOST_DEVICE inline glm::vec4 rgba8_bytes(std::uint32_t v) {
#if LFC_GPU_CODE
  const float m = 8388608.f;
  return glm::vec4(__uint_as_float(__byte_perm(v, 0x4b000000u, 0x7540u)) - m,
                   __uint_as_float(__byte_perm(v, 0x4b000000u, 0x7541u)) - m,
                   __uint_as_float(__byte_perm(v, 0x4b000000u, 0x7542u)) - m,
                   __uint_as_float(__byte_perm(v, 0x4b000000u, 0x7543u)) - m);
#else
  return glm::vec4(float(v & 0xffu), float((v >> 8) & 0xffu), float((v >> 16) & 0xffu),
                   float(v >> 24));
#endif
}

/// Bilinear blend of four texels (byte units) with weights from (fx, fy): one multiply and
/// three fused multiply-adds per channel.
LFC_HOST_DEVICE inline glm::vec4 bilinear_bytes(std::uint32_t t00, std::uint32_t t10,
                                                std::uint32_t t01, std::uint32_t t11, float fx,
                                                float fy) {
  const float gx = 1.f - fx, gy = 1.f - fy;
  const float a00 = gx * gy, a10 = fx * gy, a01 = gx * fy, a11 = fx * fy;
  const glm::vec4 c00 = rgba8_bytes(t00), c10 = rgba8_bytes(t10), c01 = rgba8_bytes(t01),
                  c11 = rgba8_bytes(t11);
  glm::vec4 r;
  for (int i = 0; i < 4; ++i)
    r[i] = fma_f(c11[i], a11, fma_f(c01[i], a01, fma_f(c10[i], a10, c00[i] * a00)));
  return r;
}

/// x / P and x % P for the page size P: a shift and a mask when P is a power of two.
struct PageDivider {
  std::uint32_t p = 1, shift = 0;
  bool pow2 = true;

  LFC_HOST_DEVICE explicit PageDivider(std::uint32_t page_size) : p(page_size) {
    pow2 = page_size != 0u && (page_size & (page_size - 1u)) == 0u;
    shift = 0;
    if (pow2)
      while ((1u << shift) < page_size) ++shift;
  }
  LFC_HOST_DEVICE std::uint32_t quot(std::uint32_t x) const { return pow2 ? x >> shift : x / p; }
};

/// The four bilinear taps of image coordinates (ix, iy) of camera c as pages and texel
/// offsets inside them, in the order (x0,y0) (x1,y0) (x0,y1) (x1,y1) of BilinearTaps.
struct PageTaps {
  PageIndex page[4];
  std::uint32_t offset[4];  ///< ty * P + tx inside the page
  float fx, fy;
};
LFC_HOST_DEVICE inline PageTaps page_taps(const SampleCamera& c, float ix, float iy,
                                          const PageDivider& div) {
  const BilinearTaps t = bilinear_taps(ix, iy, c.width, c.height);
  const std::uint32_t P = div.p;
  // x1 is x0 or x0 + 1 (clamped), so its page follows from x0's without a division.
  const std::uint32_t qx0 = div.quot(t.x0), rx0 = t.x0 - qx0 * P;
  const std::uint32_t qy0 = div.quot(t.y0), ry0 = t.y0 - qy0 * P;
  std::uint32_t qx1 = qx0, rx1 = rx0, qy1 = qy0, ry1 = ry0;
  if (t.x1 != t.x0) {
    rx1 = rx0 + 1u;
    if (rx1 == P) {
      rx1 = 0u;
      qx1 = qx0 + 1u;
    }
  }
  if (t.y1 != t.y0) {
    ry1 = ry0 + 1u;
    if (ry1 == P) {
      ry1 = 0u;
      qy1 = qy0 + 1u;
    }
  }
  const PageIndex row0 = c.first_page + qy0 * c.tiles_x, row1 = c.first_page + qy1 * c.tiles_x;
  PageTaps pt;
  pt.page[0] = row0 + qx0;
  pt.page[1] = row0 + qx1;
  pt.page[2] = row1 + qx0;
  pt.page[3] = row1 + qx1;
  pt.offset[0] = ry0 * P + rx0;
  pt.offset[1] = ry0 * P + rx1;
  pt.offset[2] = ry1 * P + rx0;
  pt.offset[3] = ry1 * P + rx1;
  pt.fx = t.fx;
  pt.fy = t.fy;
  return pt;
}

/// Reads L_k at image coordinates from the cache (resident full-resolution pages) or else
/// the fallback. Colours are in byte units (0..255), premultiplied.
struct TexelReader {
  const RaySamplingInputs* in;
  PageDivider div;
  float fallback_scale;  ///< 1 / fallback factor

  LFC_HOST_DEVICE explicit TexelReader(const RaySamplingInputs& inputs)
      : in(&inputs),
        div(inputs.grid.page_size),
        fallback_scale(1.f / float(inputs.fallback.factor)) {}

  /// Colour of camera k's image at (ix, iy) (inside the window). Returns true when the
  /// sample is missing at full resolution (read from the fallback).
  LFC_HOST_DEVICE bool read(std::uint32_t k, const SampleCamera& c, float ix, float iy,
                            glm::vec4& colour) const {
    const BilinearTaps t = bilinear_taps(ix, iy, c.width, c.height);
    const std::uint32_t P = div.p;
    const std::uint32_t qx = div.quot(t.x0), rx = t.x0 - qx * P;
    const std::uint32_t qy = div.quot(t.y0), ry = t.y0 - qy * P;
    const std::uint32_t dx = t.x1 - t.x0, dy = t.y1 - t.y0;  // 0 or 1
    const PageTableView& tab = in->table;
    if (rx + dx < P && ry + dy < P) {
      // All four taps in one page (all but ~2/P of the samples): one index entry, one
      // base address.
      const std::int32_t e = tab.entry(c.first_page + qy * c.tiles_x + qx);
      if (e == kNotResident) {
        colour = fallback(k, ix, iy);
        return true;
      }
      if (e < 0) {
        colour = bilinear_bytes(0u, 0u, 0u, 0u, t.fx, t.fy);  // EMPTY: resident, all zero
        return false;
      }
      const std::uint8_t* b =
          tab.slot_texels + (std::uint64_t(e) * (std::uint64_t(P) * P) + (ry * P + rx)) * 4u;
      const std::uint32_t row = dy * P * 4u;
      colour = bilinear_bytes(load_rgba8(b), load_rgba8(b + 4u * dx), load_rgba8(b + row),
                              load_rgba8(b + row + 4u * dx), t.fx, t.fy);
      return false;
    }
    const PageTaps pt = page_taps(c, ix, iy, div);
    const std::int32_t e00 = tab.entry(pt.page[0]), e10 = tab.entry(pt.page[1]);
    const std::int32_t e01 = tab.entry(pt.page[2]), e11 = tab.entry(pt.page[3]);
    if (e00 == kNotResident || e10 == kNotResident || e01 == kNotResident || e11 == kNotResident) {
      colour = fallback(k, ix, iy);
      return true;
    }
    colour = bilinear_bytes(fetch(e00, pt.offset[0]), fetch(e10, pt.offset[1]),
                            fetch(e01, pt.offset[2]), fetch(e11, pt.offset[3]), pt.fx, pt.fy);
    return false;
  }

  /// Texel word at `offset` inside the page of index entry `entry` (EMPTY: zero).
  LFC_HOST_DEVICE std::uint32_t fetch(std::int32_t entry, std::uint32_t offset) const {
    if (entry < 0) return 0u;  // EMPTY: resident, all zero
    const std::uint64_t page_texels = std::uint64_t(div.p) * div.p;
    return load_rgba8(in->table.slot_texels + (std::uint64_t(entry) * page_texels + offset) * 4u);
  }

  LFC_HOST_DEVICE glm::vec4 fallback(std::uint32_t k, float ix, float iy) const {
    const FallbackView& fb = in->fallback;
    if (!fb.available()) return glm::vec4(0.f);
    const FallbackImageInfo& im = fb.images[k];
    const BilinearTaps t =
        bilinear_taps(ix * fallback_scale, iy * fallback_scale, im.width, im.height);
    return bilinear_bytes(load_rgba8(fb.texel(k, t.x0, t.y0)), load_rgba8(fb.texel(k, t.x1, t.y0)),
                          load_rgba8(fb.texel(k, t.x0, t.y1)), load_rgba8(fb.texel(k, t.x1, t.y1)),
                          t.fx, t.fy);
  }
};

/// Instead of reading texels, sets pages_read[page] = 1 for every page whose residency a
/// sample queries (the ground truth for page testing). Not thread-safe.
struct PageReadRecorder {
  const RaySamplingInputs* in;
  std::uint8_t* pages_read;

  LFC_HOST_DEVICE bool read(std::uint32_t, const SampleCamera& c, float ix, float iy,
                            glm::vec4& colour) const {
    const PageTaps pt = page_taps(c, ix, iy, PageDivider(in->grid.page_size));
    for (int i = 0; i < 4; ++i) pages_read[pt.page[i]] = 1;
    colour = glm::vec4(0.f);
    return false;
  }
};

/// The record of camera k for this frame: the precomputed one, or computed now (the same
/// function, so the same floats).
LFC_HOST_DEVICE inline SampleCamera sample_camera_of(const RaySamplingInputs& in, std::uint32_t k) {
  if (in.tiles.sample_cameras) return in.tiles.sample_cameras[k];
  return make_sample_camera(in.cameras[k], in.grid.cameras[k], in.params.camera,
                            in.params.focal_depth);
}

/// The rays of one pixel as the README defines them: begin(), then step() for each
/// candidate of the pixel's tile in list order, then finish(). Callers only choose where
/// the candidates' records come from (the CPU from the frame's array, the CUDA render
/// kernel from shared memory); the arithmetic is this code in both.
struct PixelRays {
  glm::vec3 p;   ///< p_i on U
  float xc, yc;  ///< pixel position relative to the viewport centre (SampleCamera)
  float r2, inv_r;
  bool aperture;  ///< r > 0: tent weights
  glm::vec4 acc;  ///< sum of w * colour, colour in byte units
  float wsum, wreq, wmiss, accl, accl2;
  float best2;  ///< nearest candidate so far (for the smallest aperture)
  std::uint32_t best;
  bool found;
  const DepthView* depth;
  int depth_iterations;
  const RaySamplingInputs* inputs;
  std::uint32_t slabs, slab_stride;  // slab s of candidate k is image k + s * slab_stride
  /// The weight of the contribution whose samples are being read, 0 outside contribute()
  /// (the spread's samples): for readers that rank pages by ray weight (page_ray_weights).
  float read_weight;

  /// Steps 1-2. False: the pixel has no light-field rays (known transparent).
  LFC_HOST_DEVICE bool begin(const RaySamplingInputs& in, int x, int y) {
    const PinholeCamera& cam = in.params.camera;
    const glm::vec3 d = cam.pixel_direction(x, y);
    const glm::vec3 dn = glm::normalize(d);
    float t = 0.f;
    if (!in.surface.intersect(cam.eye, dn, t)) return false;
    p = cam.eye + t * dn;
    xc = float(x) - 0.5f * float(cam.width - 1);
    yc = float(y) - 0.5f * float(cam.height - 1);
    const float r = in.params.aperture_radius;
    aperture = r > 0.f;
    r2 = r * r;
    inv_r = aperture ? 1.f / r : 0.f;
    acc = glm::vec4(0.f);
    wsum = wreq = wmiss = accl = accl2 = 0.f;
    read_weight = 0.f;
    best2 = 0.f;
    best = 0u;
    found = false;
    depth = &in.fallback.depth;
    depth_iterations = in.params.depth_iterations;
    inputs = &in;
    slabs = in.slabs > 1u ? in.slabs : 1u;
    slab_stride = in.cameras.count / slabs;
    return true;
  }

  /// Step 3 for candidate camera k: tent weight within r (and the nearest so far).
  template <class Reader>
  LFC_HOST_DEVICE void step(const SampleCamera& c, std::uint32_t k, const Reader& reader) {
    const float vx = c.cx - p.x, vy = c.cy - p.y, vz = c.cz - p.z;
    const float d2 = fma_f(vz, vz, fma_f(vy, vy, vx * vx));
    // The nearest candidate is only read when no tent weight is positive in the end.
    if (!(wsum > 0.f) && (!found || d2 < best2)) {
      found = true;
      best2 = d2;
      best = k;
    }
    if (aperture && d2 < r2) {
      const float w = fma_f(-sqrtf(d2), inv_r, 1.f);
      if (w > 0.f) contribute(c, k, w, reader);
    }
  }

  /// Depth-aware sampling (README): moves the sample point (X, Y, Z) of camera k from the
  /// focal plane along the pixel's ray to where it meets camera k's depth layer, by
  /// fixed-point steps: project, read the layer's depth D there (clamped to the camera's
  /// depth range, which page testing covers), put the point at depth D. Leaves the focal
  /// point when the ray does not move away from camera k's plane.
  LFC_HOST_DEVICE void depth_point(const SampleCamera& c, std::uint32_t k, float& X, float& Y,
                                   float& Z, std::uint32_t plane = 0) const {
    const float dX = X - c.xe, dY = Y - c.ye, dZ = Z - c.ze;
    if (!(dZ > 0.f)) return;
    const float inv_dz = 1.f / dZ;
    float sigma = 1.f;
    for (int i = 0; i < depth_iterations; ++i) {
      const float Zs = fma_f(sigma, dZ, c.ze);
      if (!(Zs > c.min_depth)) break;
      const float rz = 1.f / Zs;
      const float ix = fma_f(fma_f(sigma, dX, c.xe), rz, c.px);
      const float iy = fma_f(fma_f(sigma, dY, c.ye), rz, c.py);
      float D = depth->depth(k, ix, iy, plane);
      D = D < c.depth_near ? c.depth_near : (D > c.depth_far ? c.depth_far : D);
      const float next = (D - c.ze) * inv_dz;
      // A fixed point reached exactly: the remaining steps would repeat this one.
      if (next == sigma) break;
      sigma = next;
    }
    X = fma_f(sigma, dX, c.xe);
    Y = fma_f(sigma, dY, c.ye);
    Z = fma_f(sigma, dZ, c.ze);
  }

  /// Step 4 for one contributing camera: proj_k of the sample point (f_i, or where the ray
  /// meets the camera's depth layer), transparent outside its window or behind it, else
  /// one bilinear sample (with depth slabs: one per slab, composited).
  template <class Reader>
  LFC_HOST_DEVICE void contribute(const SampleCamera& c, std::uint32_t k, float w,
                                  const Reader& reader) {
    wsum += w;
    glm::vec4 colour;
    bool missing;
    read_weight = w;
    if (slabs > 1u) {
      const bool any = composite_slabs(c, k, reader, colour, missing);
      read_weight = 0.f;
      if (!any) return;
    } else {
      float ix, iy;
      if (!sample_point(c, k, ix, iy)) {
        read_weight = 0.f;
        return;  // outside its window or behind: needs no page
      }
      missing = reader.read(k, c, ix, iy, colour);
      read_weight = 0.f;
    }
    wreq += w;
    if (missing) wmiss += w;
    for (int i = 0; i < 4; ++i) acc[i] = fma_f(w, colour[i], acc[i]);
    const float l = luminance(colour);
    accl = fma_f(w, l, accl);
    accl2 = fma_f(w * l, l, accl2);
  }

  /// Camera k's sample as its slabs give it (README "Depth slabs"): each slab image
  /// sampled where the ray meets that slab's depth layer, composited front to back (byte
  /// units, premultiplied). False when no slab's sample lies in the window (known
  /// transparent); `missing` when some slab's page was not resident.
  template <class Reader>
  LFC_HOST_DEVICE bool composite_slabs(const SampleCamera& c0, std::uint32_t k,
                                       const Reader& reader, glm::vec4& colour,
                                       bool& missing) const {
    colour = glm::vec4(0.f);
    missing = false;
    bool any = false;
    for (std::uint32_t s = 0; s < slabs; ++s) {
      const std::uint32_t j = k + s * slab_stride;
      const SampleCamera c = s == 0u ? c0 : sample_camera_of(*inputs, j);
      float ix, iy;
      if (!sample_point(c, j, ix, iy)) continue;
      any = true;
      glm::vec4 part;
      if (reader.read(j, c, ix, iy, part)) missing = true;
      const float through = fma_f(-colour[3], 1.f / 255.f, 1.f);  // what the slabs in front pass
      for (int i = 0; i < 4; ++i) colour[i] = fma_f(through, part[i], colour[i]);
    }
    return any;
  }

  /// Where this pixel's ray samples camera k (the focal point, or on its depth layer), in
  /// its image; false behind the camera or outside its window (known transparent).
  LFC_HOST_DEVICE bool sample_point(const SampleCamera& c, std::uint32_t k, float& ix,
                                    float& iy, std::uint32_t plane = 0) const {
    float Z = fma_f(c.hz0, xc, fma_f(c.hz1, yc, c.hz2));
    float X = fma_f(c.hx0, xc, fma_f(c.hx1, yc, c.hx2));
    float Y = fma_f(c.hy0, xc, fma_f(c.hy1, yc, c.hy2));
    if (depth_iterations > 0 && c.depth_far > 0.f && depth->available(k))
      depth_point(c, k, X, Y, Z, plane);
    if (!(Z > c.min_depth)) return false;
    const float rz = 1.f / Z;
    ix = fma_f(X, rz, c.px);
    iy = fma_f(Y, rz, c.py);
    return ix >= 0.f && iy >= 0.f && ix <= c.wf && iy <= c.hf;
  }

  LFC_HOST_DEVICE static float luminance(const glm::vec4& colour) {
    return fma_f(0.299f, colour[0], fma_f(0.587f, colour[1], 0.114f * colour[2]));
  }

  /// A sample read for the spread alone: through the reader like any other (page tests
  /// see it), its weight and missing state not counted.
  template <class Reader>
  LFC_HOST_DEVICE static float spread_sample(const Reader& reader, const SampleCamera& c,
                                             std::uint32_t k, float ix, float iy) {
    glm::vec4 colour;
    reader.read(k, c, ix, iy, colour);
    return luminance(colour);
  }

  /// The nearest candidate alone if no tent weight was positive, then step 5.
  /// `record(k)` gives camera k's SampleCamera.
  template <class Reader, class Records>
  LFC_HOST_DEVICE PixelSample finish(const RaySamplingInputs& in, const Reader& reader,
                                     const Records& record) {
    PixelSample out;
    float quartile_spread = -1.f;
    if (!(wsum > 0.f)) {
      if (!found) return out;  // cannot happen for a tile whose region has rays
      const SampleCamera cb = record(best);
      contribute(cb, best, 1.f, reader);
      // One sample has no spread of its own: the camera's samples where the ray meets its
      // quartile planes (a quarter and three quarters of the opacity) tell how much it
      // depends on where in a translucent extent it lands. Their difference stands for
      // the spread (two samples 2 s apart have deviation s, but the quartiles bound only
      // the middle half of the extent; measured in docs/engine.md).
      // With depth slabs, the largest of the slabs' quartile differences.
      float x1, y1, x2, y2;
      if (wreq > 0.f && depth->planes >= DepthField::kPlanesWithQuartiles &&
          depth_iterations > 0)
        for (std::uint32_t s = 0; s < slabs; ++s) {
          const std::uint32_t j = best + s * slab_stride;
          const SampleCamera cj = s == 0u ? cb : record(j);
          if (cj.depth_far > 0.f && depth->available(j) && sample_point(cj, j, x1, y1, 1u) &&
              sample_point(cj, j, x2, y2, 2u)) {
            float d = spread_sample(reader, cj, j, x1, y1) - spread_sample(reader, cj, j, x2, y2);
            d = d < 0.f ? -d : d;
            quartile_spread = d > quartile_spread ? d : quartile_spread;
          }
        }
    }
    // 5. Normalized premultiplied colour, missing contribution, level of detail.
    out.rgba = acc * (1.f / (255.f * wsum));
    out.weight = wsum;
    out.required = wreq;
    out.missing = wmiss;
    if (quartile_spread >= 0.f) {
      out.spread = quartile_spread;
    } else if (wreq > 0.f) {
      const float m = accl / wreq;
      const float v = fma_f(-m, m, accl2 / wreq);
      out.spread = v > 0.f ? sqrtf(v) : 0.f;
    }
    out.lod = wmiss > 0.f ? (in.fallback.available() ? kLodFallback : kLodNone) : kLodFull;
    return out;
  }
};

/// The rays of pixel (x, y) as the README defines them, each read through `reader`.
template <class Reader>
LFC_HOST_DEVICE inline PixelSample sample_pixel_with(const RaySamplingInputs& in, int x, int y,
                                                     const Reader& reader) {
  PixelRays rays;
  if (!rays.begin(in, x, y)) return PixelSample{};  // no rays: known transparent
  const std::uint32_t* cand;
  std::uint32_t n;
  in.tiles.list(in.tiles.tile_of(x, y), cand, n);
  for (std::uint32_t i = 0; i < n; ++i) rays.step(sample_camera_of(in, cand[i]), cand[i], reader);
  return rays.finish(in, reader, [&](std::uint32_t k) { return sample_camera_of(in, k); });
}

/// Ray sampling of pixel (x, y) from the cache and the fallback light field.
LFC_HOST_DEVICE inline PixelSample sample_pixel(const RaySamplingInputs& in, int x, int y) {
  const TexelReader reader(in);
  return sample_pixel_with(in, x, y, reader);
}

}  // namespace lfc
