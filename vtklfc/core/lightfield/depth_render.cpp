#include "vtklfc/core/lightfield/depth_render.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/worker_pool.h"

namespace lfc {

namespace {

constexpr int kBrick = 8;
/// Rays that accumulate less opacity than this have no depth of their own.
constexpr double kMinOpacity = 1.0 / 512.0;
/// Compositing stops once the transmittance is below this (the rest cannot move the depth).
constexpr double kStopTransmittance = 0.004;

/// Trilinear voxel values and per-step opacity of one volume of element type T.
template <class T>
struct Sampler {
  const T* v;
  std::int64_t nx, ny, nz;
  glm::dvec3 inv_spacing;
  const std::vector<float>* alpha;  // per step
  double lo, scale;                 // table index = (value - lo) * scale

  double value(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return double(v[(z * ny + y) * nx + x]);
  }
  double at(const glm::dvec3& world) const {
    const glm::dvec3 g = world * inv_spacing;
    const double gx = std::clamp(g.x, 0.0, double(nx - 1));
    const double gy = std::clamp(g.y, 0.0, double(ny - 1));
    const double gz = std::clamp(g.z, 0.0, double(nz - 1));
    const std::int64_t x0 = std::int64_t(gx), y0 = std::int64_t(gy), z0 = std::int64_t(gz);
    const std::int64_t x1 = std::min(x0 + 1, nx - 1), y1 = std::min(y0 + 1, ny - 1),
                       z1 = std::min(z0 + 1, nz - 1);
    const double fx = gx - double(x0), fy = gy - double(y0), fz = gz - double(z0);
    auto lerp = [](double a, double b, double f) { return a + f * (b - a); };
    const double c00 = lerp(value(x0, y0, z0), value(x1, y0, z0), fx);
    const double c10 = lerp(value(x0, y1, z0), value(x1, y1, z0), fx);
    const double c01 = lerp(value(x0, y0, z1), value(x1, y0, z1), fx);
    const double c11 = lerp(value(x0, y1, z1), value(x1, y1, z1), fx);
    return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
  }
  double opacity(double value) const {
    const std::vector<float>& a = *alpha;
    const double u = std::clamp((value - lo) * scale, 0.0, double(a.size() - 1));
    const std::size_t i = std::min(std::size_t(u), a.size() - 2);
    const double f = u - double(i);
    return double(a[i]) + f * double(a[i + 1] - a[i]);
  }
};

/// Which 8^3 bricks can hold opacity (the voxels of a brick and of its +1 border, which
/// trilinear samples inside it read).
struct BrickMask {
  std::int64_t bx = 0, by = 0, bz = 0;
  std::vector<std::uint8_t> busy;
  bool at(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return busy[std::size_t((z * by + y) * bx + x)] != 0;
  }
};

template <class T>
BrickMask brick_mask(const Sampler<T>& s) {
  BrickMask m;
  m.bx = (s.nx + kBrick - 1) / kBrick;
  m.by = (s.ny + kBrick - 1) / kBrick;
  m.bz = (s.nz + kBrick - 1) / kBrick;
  m.busy.assign(std::size_t(m.bx * m.by * m.bz), 0);
  const std::vector<float>& a = *s.alpha;
  for (std::int64_t z = 0; z < m.bz; ++z)
    for (std::int64_t y = 0; y < m.by; ++y)
      for (std::int64_t x = 0; x < m.bx; ++x) {
        double vmin = 1e300, vmax = -1e300;
        for (std::int64_t k = z * kBrick; k <= std::min(s.nz - 1, (z + 1) * kBrick); ++k)
          for (std::int64_t j = y * kBrick; j <= std::min(s.ny - 1, (y + 1) * kBrick); ++j)
            for (std::int64_t i = x * kBrick; i <= std::min(s.nx - 1, (x + 1) * kBrick); ++i) {
              const double v = s.value(i, j, k);
              vmin = std::min(vmin, v);
              vmax = std::max(vmax, v);
            }
        const double u0 = std::clamp((vmin - s.lo) * s.scale, 0.0, double(a.size() - 1));
        const double u1 = std::clamp((vmax - s.lo) * s.scale, 0.0, double(a.size() - 1));
        // The table is linear between entries: entries floor(u0) to ceil(u1) decide.
        bool any = false;
        const std::size_t last = std::min(a.size() - 1, std::size_t(std::ceil(u1)));
        for (std::size_t i = std::size_t(u0); i <= last; ++i)
          any = any || a[i] > 0.f;
        m.busy[std::size_t((z * m.by + y) * m.bx + x)] = any ? 1 : 0;
      }
  return m;
}

/// Fills the texels without depth (NaN) from their valid 8-neighbours, ring by ring.
void fill_holes(std::vector<float>& d, std::uint32_t w, std::uint32_t h, float empty_depth) {
  std::vector<float> next;
  bool any_valid = false;
  for (float v : d) any_valid = any_valid || !std::isnan(v);
  if (!any_valid) {
    std::fill(d.begin(), d.end(), empty_depth);
    return;
  }
  for (;;) {
    bool holes = false;
    next = d;
    for (std::uint32_t y = 0; y < h; ++y)
      for (std::uint32_t x = 0; x < w; ++x) {
        if (!std::isnan(d[std::size_t(y) * w + x])) continue;
        double sum = 0.0;
        int n = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = int(x) + dx, yy = int(y) + dy;
            if (xx < 0 || yy < 0 || xx >= int(w) || yy >= int(h)) continue;
            const float v = d[std::size_t(yy) * w + std::size_t(xx)];
            if (!std::isnan(v)) {
              sum += v;
              ++n;
            }
          }
        if (n > 0)
          next[std::size_t(y) * w + x] = float(sum / n);
        else
          holes = true;
      }
    d.swap(next);
    if (!holes) return;
  }
}

/// The ray parameter of the first sample by which the accumulated weight reaches `target`
/// (the last sample's if rounding keeps it short).
double param_at_weight(const std::vector<double>& weights, const std::vector<double>& params,
                       double target) {
  double acc = 0.0;
  for (std::size_t m = 0; m < weights.size(); ++m) {
    acc += weights[m];
    if (acc >= target) return params[m];
  }
  return params.back();
}

/// Rows j0, j0 + stride, ... of camera k's depth image (NaN where a ray has no depth).
template <class T>
void render_rows(const Sampler<T>& s, const BrickMask& bricks, const Box& box,
                 const LightField& lf, std::uint32_t k, std::uint32_t w, std::uint32_t h,
                 std::uint32_t j0, std::uint32_t stride, const DepthRenderOptions& o, double step,
                 std::vector<float>& depth) {
  const LFCamera& cam = lf.camera(k);
  const glm::dvec3 u(cam.centre), n(cam.normal);
  const double f = double(o.factor);
  const glm::dvec3 brick_size = glm::dvec3(double(kBrick)) / s.inv_spacing;
  std::vector<double> weights;  // HalfOpacity, quartiles: the samples' weights and ray parameters
  std::vector<double> params;
  const bool keep = o.estimate == DepthEstimate::HalfOpacity || o.quartiles;
  const std::size_t plane = std::size_t(w) * h;
  double slab_near = -1e300, slab_far = 1e300;
  // A slab light field's image k is one slab of its camera; otherwise the options say.
  const DepthSlab slab = lf.slab_count() > 1 ? lf.slab_of_image(k) : o.slab;
  if (!slab.whole()) slab_depths(cam, lf.bounds(), slab, slab_near, slab_far);
  for (std::uint32_t j = j0; j < h; j += stride)
    for (std::uint32_t i = 0; i < w; ++i) {
      const glm::dvec3 q(cam.unproject(float((i + 0.5) * f), float((j + 0.5) * f)));
      const glm::dvec3 d = glm::normalize(q - u);
      double t0, t1;
      if (!clip_ray(u, d, box.lo, box.hi, t0, t1)) continue;
      if (!clip_to_slab(slab_near, slab_far, d, n, t0, t1)) continue;
      double transmittance = 1.0, wsum = 0.0, wt = 0.0;
      weights.clear();
      params.clear();
      for (double t = t0 + 0.5 * step; t < t1 && transmittance > kStopTransmittance;) {
        const glm::dvec3 p = u + t * d;
        const glm::dvec3 b = p / brick_size;
        const std::int64_t bx = std::clamp(std::int64_t(b.x), std::int64_t(0), bricks.bx - 1);
        const std::int64_t by = std::clamp(std::int64_t(b.y), std::int64_t(0), bricks.by - 1);
        const std::int64_t bz = std::clamp(std::int64_t(b.z), std::int64_t(0), bricks.bz - 1);
        if (!bricks.at(bx, by, bz)) {
          // Skip to where the ray leaves this brick, on the step grid.
          const glm::dvec3 lo = glm::dvec3(double(bx), double(by), double(bz)) * brick_size;
          double be0, be1;
          if (clip_ray(p, d, lo, lo + brick_size, be0, be1) && be1 > 0.0) {
            const double steps = std::ceil(be1 / step);
            t += std::max(1.0, steps) * step;
          } else {
            t += step;
          }
          continue;
        }
        const double a = s.opacity(s.at(p));
        if (a > 0.0) {
          const double wgt = transmittance * a;
          wsum += wgt;
          wt += wgt * t;
          if (keep) {
            weights.push_back(wgt);
            params.push_back(t);
          }
          transmittance *= 1.0 - a;
        }
        t += step;
      }
      if (wsum < kMinOpacity) continue;
      const double t_depth = o.estimate == DepthEstimate::HalfOpacity
                                 ? param_at_weight(weights, params, 0.5 * wsum)
                                 : wt / wsum;
      const std::size_t at = std::size_t(j) * w + i;
      depth[at] = float(t_depth * glm::dot(d, n));
      if (o.quartiles) {
        depth[plane + at] = float(param_at_weight(weights, params, 0.25 * wsum) * glm::dot(d, n));
        depth[2 * plane + at] =
            float(param_at_weight(weights, params, 0.75 * wsum) * glm::dot(d, n));
      }
    }
}

/// Camera k's depth image on `threads` threads (rows interleaved), holes filled.
template <class T>
void render_camera(const Sampler<T>& s, const BrickMask& bricks, const Box& box,
                   const LightField& lf, std::uint32_t k, std::uint32_t w, std::uint32_t h,
                   const DepthRenderOptions& o, double step, int threads,
                   std::vector<float>& depth) {
  depth.assign(std::size_t(o.planes()) * w * h, std::nanf(""));
  const std::uint32_t t = std::uint32_t(std::max(1, std::min(threads, int(h))));
  if (t == 1) {
    render_rows(s, bricks, box, lf, k, w, h, 0, 1, o, step, depth);
  } else {
    std::vector<std::thread> pool;
    for (std::uint32_t i = 0; i < t; ++i)
      pool.emplace_back([&, i] { render_rows(s, bricks, box, lf, k, w, h, i, t, o, step, depth); });
    for (std::thread& th : pool) th.join();
  }
  const LFCamera& cam = lf.camera(k);
  const float empty_depth =
      float(glm::dot(box.center() - glm::dvec3(cam.centre), glm::dvec3(cam.normal)));
  std::vector<float> one;
  for (std::uint32_t l = 0; l < o.planes(); ++l) {
    const auto first = depth.begin() + std::ptrdiff_t(l) * w * h;
    one.assign(first, first + std::ptrdiff_t(w) * h);
    fill_holes(one, w, h, empty_depth);
    std::copy(one.begin(), one.end(), first);
  }
}

template <class T>
Sampler<T> make_sampler(const Volume& volume, const OpacityTable& opacity,
                        const std::vector<float>& alpha_step) {
  const VolumeGrid& g = volume.grid();
  Sampler<T> s;
  s.v = static_cast<const T*>(volume.data());
  s.nx = g.nx;
  s.ny = g.ny;
  s.nz = g.nz;
  s.inv_spacing = 1.0 / g.spacing;
  s.alpha = &alpha_step;
  s.lo = opacity.lo;
  s.scale = double(opacity.alpha.size() - 1) / (opacity.hi - opacity.lo);
  return s;
}

}  // namespace

struct DepthRenderer::Impl {
  virtual ~Impl() = default;
  virtual void render(const LightField& lf, std::uint32_t k, std::uint32_t w, std::uint32_t h,
                      int threads, std::vector<float>& depth) const = 0;
  virtual Box opaque_bounds() const = 0;
};

namespace {

template <class T>
struct TypedRenderer final : DepthRenderer::Impl {
  std::vector<float> alpha_step;
  Sampler<T> sampler;
  BrickMask bricks;
  Box box;
  DepthRenderOptions options;
  double step;

  TypedRenderer(const Volume& volume, const OpacityTable& opacity, const DepthRenderOptions& o,
                double step_)
      : box(volume.grid().bounds()), options(o), step(step_) {
    alpha_step.resize(opacity.alpha.size());
    const double e = step / opacity.unit_distance;
    for (std::size_t i = 0; i < alpha_step.size(); ++i) {
      const double a = std::clamp(double(opacity.alpha[i]), 0.0, 1.0);
      alpha_step[i] = float(a >= 1.0 ? 1.0 : 1.0 - std::pow(1.0 - a, e));
    }
    sampler = make_sampler<T>(volume, opacity, alpha_step);
    bricks = brick_mask(sampler);
  }
  void render(const LightField& lf, std::uint32_t k, std::uint32_t w, std::uint32_t h,
              int threads, std::vector<float>& depth) const override {
    render_camera(sampler, bricks, box, lf, k, w, h, options, step, threads, depth);
  }
  Box opaque_bounds() const override {
    std::int64_t lo[3] = {bricks.bx, bricks.by, bricks.bz}, hi[3] = {-1, -1, -1};
    for (std::int64_t z = 0; z < bricks.bz; ++z)
      for (std::int64_t y = 0; y < bricks.by; ++y)
        for (std::int64_t x = 0; x < bricks.bx; ++x) {
          if (!bricks.at(x, y, z)) continue;
          const std::int64_t b[3] = {x, y, z};
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], b[a]);
            hi[a] = std::max(hi[a], b[a]);
          }
        }
    if (hi[0] < 0) return box;  // nothing can show: the whole box
    // Brick b spans voxels b * 8 to (b + 1) * 8 (its +1 border, which its samples read).
    const std::int64_t n[3] = {sampler.nx, sampler.ny, sampler.nz};
    Box out;
    for (int a = 0; a < 3; ++a) {
      const double sp = 1.0 / sampler.inv_spacing[a];
      out.lo[a] = double(lo[a] * kBrick) * sp;
      out.hi[a] = double(std::min(n[a] - 1, (hi[a] + 1) * kBrick)) * sp;
    }
    return out;
  }
};

}  // namespace

DepthRenderer::DepthRenderer(const Volume& volume, const OpacityTable& opacity,
                             const DepthRenderOptions& o)
    : options_(o) {
  LFC_CHECK_MSG(o.factor >= 1 && o.factor <= 64, "depth factor " << o.factor << " (1 to 64)");
  LFC_CHECK_MSG(opacity.alpha.size() >= 2 && opacity.hi > opacity.lo &&
                    opacity.unit_distance > 0.0,
                "depth rendering: opacity table of " << opacity.alpha.size() << " entries over ["
                                                     << opacity.lo << ", " << opacity.hi << "]");
  double step = o.step;
  if (!(step > 0.0)) {
    const glm::dvec3 sp = volume.grid().spacing;
    step = std::min(sp.x, std::min(sp.y, sp.z));
  }
  switch (volume.type()) {
    case VoxelType::UInt8: impl_ = std::make_unique<TypedRenderer<std::uint8_t>>(volume, opacity, o, step); break;
    case VoxelType::Int8: impl_ = std::make_unique<TypedRenderer<std::int8_t>>(volume, opacity, o, step); break;
    case VoxelType::UInt16: impl_ = std::make_unique<TypedRenderer<std::uint16_t>>(volume, opacity, o, step); break;
    case VoxelType::Int16: impl_ = std::make_unique<TypedRenderer<std::int16_t>>(volume, opacity, o, step); break;
    case VoxelType::UInt32: impl_ = std::make_unique<TypedRenderer<std::uint32_t>>(volume, opacity, o, step); break;
    case VoxelType::Int32: impl_ = std::make_unique<TypedRenderer<std::int32_t>>(volume, opacity, o, step); break;
    case VoxelType::Float32: impl_ = std::make_unique<TypedRenderer<float>>(volume, opacity, o, step); break;
  }
  LFC_CHECK_MSG(impl_ != nullptr, "depth rendering: unknown voxel type");
}

DepthRenderer::~DepthRenderer() = default;

Box DepthRenderer::opaque_bounds() const { return impl_->opaque_bounds(); }

Box opaque_bounds(const Volume& volume, const OpacityTable& opacity) {
  return DepthRenderer(volume, opacity, DepthRenderOptions{}).opaque_bounds();
}

void DepthRenderer::render(const LightField& lf, std::uint32_t k, DepthField& field) const {
  LFC_CHECK_MSG(k < lf.image_count() && field.camera_count() == lf.image_count() &&
                    field.factor() == options_.factor && field.planes() == options_.planes(),
                "depth image of camera " << k << ": field and light field do not match");
  std::vector<float> depth;
  render_image(lf, k, field.width(k), field.height(k), depth);
  field.set_image(k, depth.data());
}

void DepthRenderer::render_image(const LightField& lf, std::uint32_t k, std::uint32_t w,
                                 std::uint32_t h, std::vector<float>& depth, int threads) const {
  LFC_CHECK_MSG(k < lf.image_count(), "depth image of camera " << k);
  if (threads <= 0) threads = options_.threads;
  if (threads <= 0) threads = std::max(1, int(std::thread::hardware_concurrency()));
  impl_->render(lf, k, w, h, threads, depth);
}

void set_box_depth_ranges(LightField& lf) {
  const Box b = lf.bounds();
  std::vector<float> near(lf.image_count(), 0.f), far(lf.image_count(), 0.f);
  for (std::uint32_t k = 0; k < lf.image_count(); ++k) {
    const LFCamera& c = lf.camera(k);
    double lo, hi;
    box_depth_range(c, b, lo, hi);
    // A camera whose plane cuts the box keeps focal-plane sampling.
    if (lo > 2.0 * double(c.min_depth()) && hi > lo) {
      near[k] = float(lo);
      far[k] = float(hi);
    }
  }
  lf.set_depth_ranges(near, far);
}

DepthField render_depth_field(const Volume& volume, const OpacityTable& opacity,
                              const LightField& lf, const DepthRenderOptions& o,
                              const std::function<bool(std::uint32_t, std::uint32_t)>& progress) {
  return render_depth_field(DepthRenderer(volume, opacity, o), lf, o.threads, progress);
}

DepthField render_depth_field(const DepthRenderer& renderer, const LightField& lf, int threads,
                              const std::function<bool(std::uint32_t, std::uint32_t)>& progress) {
  DepthField field(lf, renderer.options().factor, renderer.options().planes());
  if (threads <= 0) threads = std::max(1, int(std::thread::hardware_concurrency()));
  WorkerPool pool(threads);
  const std::uint32_t n = lf.image_count();
  // Batches of cameras, so progress is reported (and a stop honoured) between them.
  const std::uint32_t batch = std::uint32_t(std::max(1, threads * 2));
  std::vector<std::vector<float>> images(batch);
  for (std::uint32_t first = 0; first < n; first += batch) {
    const std::uint32_t count = std::min(batch, n - first);
    pool.run(count, [&](std::size_t i) {
      const std::uint32_t k = first + std::uint32_t(i);
      renderer.render_image(lf, k, field.width(k), field.height(k), images[i], 1);
    });
    for (std::uint32_t i = 0; i < count; ++i) field.set_image(first + i, images[i].data());
    if (progress && !progress(first + count, n)) break;
  }
  return field;
}

void set_depth_ranges(const DepthField& field, LightField& lf) {
  LFC_CHECK_MSG(field.camera_count() == lf.image_count(),
                "depth field of " << field.camera_count() << " images for a light field of "
                                  << lf.image_count());
  std::vector<float> near(lf.image_count(), 0.f), far(lf.image_count(), 0.f);
  for (std::uint32_t k = 0; k < lf.image_count(); ++k)
    if (field.has_image(k)) field.range(k, near[k], far[k]);
  lf.set_depth_ranges(near, far);
}

}  // namespace lfc
