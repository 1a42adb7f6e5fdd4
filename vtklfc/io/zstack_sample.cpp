#include "vtklfc/io/zstack_sample.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <future>
#include <thread>

#include <glm/geometric.hpp>

#include "vtklfc/core/error.h"
#include "vtklfc/io/batch_math.h"
#include "vtklfc/io/zstack_tiff.h"
#include "vtklfc/io/zstack_writer.h"

namespace lfc::io {

namespace {

// ---- deterministic randomness: a counter-based hash, no library distributions ----

std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::uint64_t hash4(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  return mix64(seed ^ mix64(a ^ mix64(b ^ mix64(c))));
}

double unit_double(std::uint64_t h) {
  return double(h >> 11) * (1.0 / 9007199254740992.0);
}

// Sequential generator for the scene (cell placement): splitmix64.
struct Rng {
  std::uint64_t state;
  explicit Rng(std::uint64_t seed) : state(mix64(seed ^ 0x5A17E5A17E5ull)) {}
  double uniform() {
    state += 0x9E3779B97F4A7C15ull;
    return unit_double(mix64(state));
  }
  double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
};

// Smooth value noise in [0, 1] on a lattice of `cell` micron. The hashes of the last
// lattice cell's corners are kept: neighbouring voxels share a lattice cell (it is several
// voxels wide), and the sum is the same, in the same order, either way.
class ValueNoise {
 public:
  ValueNoise(std::uint64_t seed, double cell) : seed_(seed), cell_(cell) {}
  double operator()(const glm::dvec3& p) {
    const glm::dvec3 q = p / cell_;
    const glm::dvec3 f = glm::floor(q);
    glm::dvec3 t = q - f;
    t = t * t * (3.0 - 2.0 * t);
    const auto i = std::int64_t(f.x), j = std::int64_t(f.y), k = std::int64_t(f.z);
    if (!valid_ || i != i_ || j != j_ || k != k_) {
      for (int c = 0; c < 8; ++c)
        corner_[c] =
            unit_double(hash4(seed_, std::uint64_t(i + (c & 1)), std::uint64_t(j + ((c >> 1) & 1)),
                              std::uint64_t(k + ((c >> 2) & 1))));
      i_ = i, j_ = j, k_ = k, valid_ = true;
    }
    double v = 0.0;
    for (int c = 0; c < 8; ++c) {
      const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
      const double w = (dx ? t.x : 1 - t.x) * (dy ? t.y : 1 - t.y) * (dz ? t.z : 1 - t.z);
      v += w * corner_[c];
    }
    return v;
  }

 private:
  std::uint64_t seed_;
  double cell_;
  bool valid_ = false;
  std::int64_t i_ = 0, j_ = 0, k_ = 0;
  double corner_[8] = {};
};

// Optics and camera, in micron and photo-electrons.
constexpr double kPsfXY = 0.14;        // PSF sigma in x/y
constexpr double kPsfZ = 0.45;         // PSF sigma in z: axial blur about 3x lateral
constexpr double kMembrane = 0.06;     // membrane half-thickness (sigma)
constexpr double kNucleusEdge = 0.12;  // intrinsic softness of the nuclear edge
constexpr double kMargin = 1.6;        // beyond radius + margin a cell contributes nothing
constexpr double kGain = 1400.0;       // photo-electrons per unit of brightness
constexpr double kAutofluorescence = 25.0;
constexpr double kOffset = 100.0;      // camera offset (counts)
constexpr double kReadNoise = 3.0;     // counts
constexpr double kAttenuation = 80.0;  // micron: signal falls off with depth
// Square tiles of a slice (voxels a side) whose nearby cells and spots are found once:
// smaller tiles keep fewer to test per voxel, at more grid walks; any size gives the same
// voxels (the per-voxel tests decide).
constexpr std::int64_t kSampleTile = 16;

double edge_sigma(double intrinsic, const glm::dvec3& n) {
  return std::sqrt(intrinsic * intrinsic + kPsfXY * kPsfXY * (n.x * n.x + n.y * n.y) +
                   kPsfZ * kPsfZ * n.z * n.z);
}

SampleStack::Spot make_spot(const glm::dvec3& pos, double sigma, double amplitude) {
  SampleStack::Spot s;
  s.pos = pos;
  s.sigma = sigma;
  s.amplitude = amplitude;
  s.vxy = sigma * sigma + kPsfXY * kPsfXY;
  s.vz = sigma * sigma + kPsfZ * kPsfZ;
  s.peak = amplitude * (sigma * sigma / s.vxy) * std::sqrt(sigma * sigma / s.vz);
  return s;
}

}  // namespace

SampleStack::~SampleStack() = default;

SampleStack::SampleStack(const SampleOptions& options, const ProgressFn& placing) : opt_(options) {
  if (opt_.nx <= 0 || opt_.ny <= 0 || opt_.nz <= 0) throw Error("sample: size must be positive");
  for (int a = 0; a < 3; ++a)
    if (!(opt_.spacing[a] > 0.0) || !std::isfinite(opt_.spacing[a]))
      throw Error("sample: spacing must be positive");
  const glm::dvec3 size =
      glm::dvec3(double(opt_.nx), double(opt_.ny), double(opt_.nz)) * opt_.spacing;
  Rng rng(opt_.seed);

  // A colony: cell centres inside an ellipsoid filling most of the field of view and the
  // middle of the depth, placed by dart throwing with a minimum gap.
  const double r_min = 3.0, r_max = 4.3;
  const glm::dvec3 mid = 0.5 * size;
  const glm::dvec3 colony(std::max(0.5, 0.5 * size.x - r_max), std::max(0.5, 0.5 * size.y - r_max),
                          std::max(0.3, 0.5 * size.z - r_max - 0.6));
  // Enough darts to pack the colony (cells included) to about 70 %.
  const double r_mean = 0.5 * (r_min + r_max);
  const double outer = 4.18879 * (colony.x + r_mean) * (colony.y + r_mean) * (colony.z + r_mean);
  const double target_cells = std::max(1.0, outer * 0.7 / (4.18879 * r_mean * r_mean * r_mean));
  bucket_ = 2.0 * (r_max + kMargin);
  const glm::dvec3 grid = glm::max(glm::dvec3(1.0), glm::ceil(size / bucket_));
  char extent[96];
  std::snprintf(extent, sizeof extent, "%.6g x %.6g x %.6g micron", size.x, size.y, size.z);
  if (grid.x * grid.y * grid.z > double(std::int64_t(1) << 26))
    throw Error(std::string("sample: the stack spans ") + extent +
                ", too large for the colony's cell grid; use a smaller --size or --spacing");
  // The colony stays in memory while slices are drawn: the cells with their spots (at most
  // 21 a cell), the grid, and the two slices write_sample_stack computes into and writes
  // from. Refuse before placing a cell what would not fit.
  const double colony_bytes =
      target_cells * double(sizeof(Cell) + 21 * sizeof(Spot) + sizeof(std::int32_t)) +
      grid.x * grid.y * grid.z * double(sizeof(buckets_[0])) +
      2.0 * double(opt_.nx) * double(opt_.ny) * 2.0;
  const std::uint64_t limit = opt_.memory_limit ? opt_.memory_limit : default_memory_limit();
  if (colony_bytes > double(limit))
    throw Error(std::string("sample: the stack spans ") + extent + ", a colony of up to " +
                std::to_string(std::int64_t(target_cells)) + " cells needing " +
                detail::human_bytes(std::uint64_t(colony_bytes)) + " of memory, more than the " +
                detail::human_bytes(limit) + " available; use a smaller --size or --spacing");
  const auto target = std::int64_t(target_cells);
  gx_ = std::int64_t(grid.x), gy_ = std::int64_t(grid.y), gz_ = std::int64_t(grid.z);
  buckets_.assign(std::size_t(gx_ * gy_ * gz_), {});
  auto bucket_of = [&](const glm::dvec3& p, std::int64_t& bx, std::int64_t& by, std::int64_t& bz) {
    bx = std::clamp<std::int64_t>(std::int64_t(p.x / bucket_), 0, gx_ - 1);
    by = std::clamp<std::int64_t>(std::int64_t(p.y / bucket_), 0, gy_ - 1);
    bz = std::clamp<std::int64_t>(std::int64_t(p.z / bucket_), 0, gz_ - 1);
  };
  // The placed cells' centres and radii by bucket, for the gap test: beside each other in
  // memory, where the cells themselves (scattered, 128 bytes each) made the test wait on
  // cache misses (most of the placement's time on large stacks).
  struct Placed {
    glm::dvec3 center;
    double radius;
  };
  std::vector<std::vector<Placed>> placed(buckets_.size());
  const std::int64_t attempts = target * 60;
  for (std::int64_t a = 0; a < attempts && std::int64_t(cells_.size()) < target; ++a) {
    if (placing && a % 8192 == 0 && !placing(std::int64_t(cells_.size()), target))
      throw Cancelled();
    glm::dvec3 u(rng.range(-1, 1), rng.range(-1, 1), rng.range(-1, 1));
    const double radius = rng.range(r_min, r_max);
    if (glm::dot(u, u) > 1.0) continue;
    const glm::dvec3 c = mid + u * colony;
    std::int64_t bx, by, bz;
    bucket_of(c, bx, by, bz);
    bool ok = true;
    for (std::int64_t k = std::max<std::int64_t>(0, bz - 1); ok && k <= std::min(gz_ - 1, bz + 1);
         ++k)
      for (std::int64_t j = std::max<std::int64_t>(0, by - 1); ok && j <= std::min(gy_ - 1, by + 1);
           ++j)
        for (std::int64_t i = std::max<std::int64_t>(0, bx - 1);
             ok && i <= std::min(gx_ - 1, bx + 1); ++i)
          for (const Placed& o : placed[std::size_t((k * gy_ + j) * gx_ + i)]) {
            if (glm::length(o.center - c) < 0.78 * (o.radius + radius)) {
              ok = false;
              break;
            }
          }
    if (!ok) continue;
    Cell cell;
    cell.center = c;
    cell.radius = radius;
    const glm::dvec3 off(rng.range(-1, 1), rng.range(-1, 1), rng.range(-0.5, 0.5));
    cell.nucleus_center = c + 0.12 * radius * off;
    const double nr = rng.range(0.40, 0.50) * radius;
    cell.nucleus_radii =
        nr * glm::dvec3(rng.range(0.85, 1.15), rng.range(0.85, 1.15), rng.range(0.75, 0.95));
    cell.membrane = rng.range(0.45, 0.75);
    cell.cytoplasm = rng.range(0.06, 0.12);
    cell.nucleus = rng.range(0.45, 0.80);
    const int nspots = 8 + int(rng.uniform() * 12.0);
    for (int s = 0; s < nspots; ++s) {
      // Vesicles in the cytoplasm, between the nucleus and the membrane.
      glm::dvec3 d(rng.range(-1, 1), rng.range(-1, 1), rng.range(-1, 1));
      const double len = glm::length(d);
      if (len < 1e-6) continue;
      d /= len;
      const double rr = rng.range(0.62, 0.85) * radius;
      cell.spots.push_back(make_spot(c + d * rr, rng.range(0.10, 0.18), rng.range(4.0, 8.0)));
    }
    const int nucleoli = 1 + int(rng.uniform() * 2.0);
    for (int s = 0; s < nucleoli; ++s) {
      const glm::dvec3 d(rng.range(-0.4, 0.4), rng.range(-0.4, 0.4), rng.range(-0.3, 0.3));
      cell.spots.push_back(make_spot(cell.nucleus_center + d * cell.nucleus_radii,
                                     rng.range(0.35, 0.5), rng.range(0.35, 0.6)));
    }
    cell.spots.shrink_to_fit();
    buckets_[std::size_t((bz * gy_ + by) * gx_ + bx)].push_back(std::int32_t(cells_.size()));
    placed[std::size_t((bz * gy_ + by) * gx_ + bx)].push_back({c, radius});
    cells_.push_back(std::move(cell));
  }
}

// What one tile needs besides its cells: per voxel, the signal's terms with their
// transcendental factors still to evaluate (their arguments), so that exp, erf, log, sin
// and cos run over the whole tile at once (batch_math) and the sums are then formed in the
// order the per-voxel formula always had.
struct SampleStack::Tile {
  struct NearSpot {
    const Spot* spot;
    int slot;  // index of its cell in `near`
    // Voxels of the current row the spot can reach (q <= 25); empty when it reaches none.
    std::int64_t x0 = 0, x1 = -1;
  };
  std::vector<const Cell*> near;
  std::vector<NearSpot> spots_near;
  std::vector<char> in_reach;  // per cell of `near`, for the voxel at hand
  ValueNoise texture;
  // Per voxel (row-major within the tile). The signal is
  //   (membrane_coef * exp(membrane_arg)) * 2.2 + cytoplasm_coef * step(cytoplasm_x)
  //   [+ nucleus_coef * step(nucleus_x)] + sum of spot_peak * exp(spot_arg)
  // where the voxel has a cell, else the spots' sum alone.
  std::vector<double> membrane_coef, membrane_arg, cytoplasm_coef, cytoplasm_x, nucleus_coef,
      nucleus_x, cytoplasm_erf, nucleus_erf;
  std::vector<char> has_cell, has_nucleus;
  std::vector<std::size_t> spot_begin;  // voxel i's spots: [spot_begin[i], spot_begin[i + 1])
  std::vector<double> spot_peak, spot_arg;
  // Noise: uniform draws, then their logarithm and angle's sine and cosine.
  std::vector<double> u1, angle, log_u1, cos_angle, sin_angle, signal;
  double pz = 0.0;  // the slice's depth, micron
  explicit Tile(std::uint64_t seed) : texture(seed ^ 0xC0FFEEull, 0.45) {}
  void resize(std::size_t voxels) {
    for (auto* v :
         {&membrane_coef, &membrane_arg, &cytoplasm_coef, &cytoplasm_x, &nucleus_coef, &nucleus_x,
          &cytoplasm_erf, &nucleus_erf, &u1, &angle, &log_u1, &cos_angle, &sin_angle, &signal})
      v->resize(voxels);
    has_cell.resize(voxels);
    has_nucleus.resize(voxels);
    spot_begin.resize(voxels + 1);
    spot_peak.clear();
    spot_arg.clear();
  }
};

namespace {

// 0.5 * (1 + erf(x)); erf is exactly +-1 in double from |x| = 6 on (most voxels lie that
// deep inside or outside an edge), so those take the exact value whatever erf gave.
double smooth_step(double x, double erf_x) {
  if (x >= 6.0) return 1.0;
  if (x <= -6.0) return 0.0;
  return 0.5 * (1.0 + erf_x);
}

constexpr double kInvSqrt2 = 0.7071067811865476;

// std::clamp(std::lround(counts), 0, 65535) without the libm call: for 0 < c < 65535 the
// fraction c - trunc(c) is exact, and lround rounds halves away from zero.
std::uint16_t to_count(double c) {
  if (!(c > 0.0)) return 0;
  if (c >= 65535.0) return 65535;
  const auto whole = std::uint32_t(c);
  return std::uint16_t(whole + (c - double(whole) >= 0.5 ? 1 : 0));
}

}  // namespace

void SampleStack::voxel_terms(std::int64_t x, const glm::dvec3& p, Tile& tile,
                              std::size_t i) const {
  // Power-diagram cells (Voronoi weighted by radius) clipped by each cell's sphere: the
  // nearest and second-nearest cells decide which boundary is closest.
  const Cell* c1 = nullptr;
  const Cell* c2 = nullptr;
  double p1 = 1e300, p2 = 1e300;
  const std::size_t ncells = tile.near.size();
  char* in_reach = tile.in_reach.data();
  for (std::size_t k = 0; k < ncells; ++k) {
    const Cell* c = tile.near[k];
    const glm::dvec3 d = p - c->center;
    const double d2 = glm::dot(d, d);
    const double reach = c->radius + kMargin;
    in_reach[k] = d2 <= reach * reach;
    if (!in_reach[k]) continue;
    const double pw = d2 - c->radius * c->radius;
    if (pw < p1) {
      p2 = p1;
      c2 = c1;
      p1 = pw;
      c1 = c;
    } else if (pw < p2) {
      p2 = pw;
      c2 = c;
    }
  }
  // Spots of the cells in reach (a spot lies inside its cell): Gaussian blobs convolved with
  // the PSF, whose peak drops as the blur spreads the same light.
  tile.spot_begin[i] = tile.spot_arg.size();
  for (const Tile::NearSpot& ns : tile.spots_near) {
    if (x < ns.x0 || x > ns.x1 || !in_reach[std::size_t(ns.slot)]) continue;
    const Spot& sp = *ns.spot;
    const glm::dvec3 e = p - sp.pos;
    const double q = (e.x * e.x + e.y * e.y) / sp.vxy + e.z * e.z / sp.vz;
    if (q > 25.0) continue;
    tile.spot_peak.push_back(sp.peak);
    tile.spot_arg.push_back(-0.5 * q);
  }
  tile.has_cell[i] = c1 != nullptr;
  tile.has_nucleus[i] = 0;
  // Neutral arguments where a term is absent: the batch evaluates every voxel.
  tile.membrane_arg[i] = tile.cytoplasm_x[i] = tile.nucleus_x[i] = 0.0;
  if (!c1) return;
  const glm::dvec3 r = p - c1->center;
  const double d1 = std::sqrt(glm::dot(r, r));
  // Signed distance to the cell boundary (positive inside) and that boundary's normal.
  double s = c1->radius - d1;
  glm::dvec3 n = d1 > 1e-9 ? r / d1 : glm::dvec3(0, 0, 1);
  if (c2) {
    const glm::dvec3 a = c2->center - c1->center;
    const double la = std::sqrt(glm::dot(a, a));
    if (la > 1e-9) {
      const double dv = (p2 - p1) / (2.0 * la);
      if (dv < s) {
        s = dv;
        n = a / la;
      }
    }
  }
  const double w = edge_sigma(kMembrane, n);
  tile.membrane_coef[i] = c1->membrane * (kMembrane / w);
  tile.membrane_arg[i] = -0.5 * s * s / (w * w);
  tile.cytoplasm_coef[i] = c1->cytoplasm;
  tile.cytoplasm_x[i] = s / w * kInvSqrt2;
  // Nucleus: a soft ellipsoid with chromatin texture.
  const glm::dvec3 q = (p - c1->nucleus_center) / c1->nucleus_radii;
  const double t = std::sqrt(glm::dot(q, q));
  if (t < 2.0) {
    const glm::dvec3 pq = p - c1->nucleus_center;
    const double dist = std::sqrt(glm::dot(pq, pq));
    const double sd =
        t > 1e-9 ? (1.0 - t) * dist / t : glm::dot(c1->nucleus_radii, glm::dvec3(1.0 / 3.0));
    glm::dvec3 g = q / c1->nucleus_radii;
    const double lg = std::sqrt(glm::dot(g, g));
    g = lg > 1e-12 ? g / lg : glm::dvec3(0, 0, 1);
    const double wn = edge_sigma(kNucleusEdge, g);
    const double texture = 0.7 + 0.45 * tile.texture(p);
    tile.has_nucleus[i] = 1;
    tile.nucleus_coef[i] = c1->nucleus * texture;
    tile.nucleus_x[i] = sd / wn * kInvSqrt2;
  }
}

// Narrows each near spot to the voxels of row y it can reach, without changing which pass
// the q <= 25 test: q only grows with e.x^2 (every operation of its formula is monotonic in
// each argument), so a row whose q at e.x = 0 exceeds 25 has none, and a voxel whose
// e.x^2 / vxy alone exceeds 25 is out; the interval is widened by a voxel each side, and
// the per-voxel test still decides inside it.
void SampleStack::row_spots(std::int64_t y, std::int64_t tx, std::int64_t tx1, Tile& tile) const {
  const glm::dvec3 sp = opt_.spacing;
  const double py = double(y) * sp.y;
  for (Tile::NearSpot& ns : tile.spots_near) {
    const Spot& spot = *ns.spot;
    const double ey = py - spot.pos.y, ez = tile.pz - spot.pos.z;
    const double q_row = (0.0 + ey * ey) / spot.vxy + ez * ez / spot.vz;
    ns.x0 = tx, ns.x1 = tx - 1;
    if (q_row > 25.0) continue;
    const double reach = 5.0 * std::sqrt(spot.vxy) * (1.0 + 1e-6);
    ns.x0 = std::max(tx, std::int64_t(std::floor((spot.pos.x - reach) / sp.x)) - 1);
    ns.x1 = std::min(tx1 - 1, std::int64_t(std::ceil((spot.pos.x + reach) / sp.x)) + 1);
  }
}

void SampleStack::signals(Tile& tile, std::size_t voxels) const {
  tile.spot_begin[voxels] = tile.spot_arg.size();
  batch::exp(tile.membrane_arg.data(), tile.membrane_arg.data(), voxels);
  batch::erf(tile.cytoplasm_x.data(), tile.cytoplasm_erf.data(), voxels);
  batch::erf(tile.nucleus_x.data(), tile.nucleus_erf.data(), voxels);
  batch::exp(tile.spot_arg.data(), tile.spot_arg.data(), tile.spot_arg.size());
  // From here membrane_arg and spot_arg hold the exponentials of their arguments.
  for (std::size_t i = 0; i < voxels; ++i) {
    double spots = 0.0;
    for (std::size_t j = tile.spot_begin[i]; j < tile.spot_begin[i + 1]; ++j)
      spots += tile.spot_peak[j] * tile.spot_arg[j];
    if (!tile.has_cell[i]) {
      tile.signal[i] = spots;
      continue;
    }
    double v = tile.membrane_coef[i] * tile.membrane_arg[i] * 2.2;
    v += tile.cytoplasm_coef[i] * smooth_step(tile.cytoplasm_x[i], tile.cytoplasm_erf[i]);
    if (tile.has_nucleus[i])
      v += tile.nucleus_coef[i] * smooth_step(tile.nucleus_x[i], tile.nucleus_erf[i]);
    tile.signal[i] = v + spots;
  }
}

void SampleStack::render_rows(std::int64_t z, std::int64_t y0, std::int64_t y1,
                              std::uint16_t* dst) const {
  const glm::dvec3 sp = opt_.spacing;
  const double pz = double(z) * sp.z;
  const double atten = std::exp(-pz / kAttenuation);
  Tile tile(opt_.seed);
  tile.pz = pz;
  // The noise hash, hash4(seed, x, y, z), with its z and y stages hoisted out of the rows.
  const std::uint64_t hz = mix64(std::uint64_t(z));
  for (std::int64_t ty = y0; ty < y1; ty += kSampleTile) {
    const std::int64_t ty1 = std::min(y1, ty + kSampleTile);
    for (std::int64_t tx = 0; tx < opt_.nx; tx += kSampleTile) {
      const std::int64_t tx1 = std::min(opt_.nx, tx + kSampleTile);
      // Cells whose reach (radius + margin) can touch this tile at depth z.
      const glm::dvec3 lo(double(tx) * sp.x, double(ty) * sp.y, pz);
      const glm::dvec3 hi(double(tx1 - 1) * sp.x, double(ty1 - 1) * sp.y, pz);
      std::vector<const Cell*>& near = tile.near;
      near.clear();
      const double reach_max = 4.3 + kMargin;
      auto clampb = [](double v, double b, std::int64_t n) {
        return std::clamp<std::int64_t>(std::int64_t(std::floor(v / b)), 0, n - 1);
      };
      const std::int64_t bx0 = clampb(lo.x - reach_max, bucket_, gx_),
                         bx1 = clampb(hi.x + reach_max, bucket_, gx_);
      const std::int64_t by0 = clampb(lo.y - reach_max, bucket_, gy_),
                         by1 = clampb(hi.y + reach_max, bucket_, gy_);
      const std::int64_t bz0 = clampb(pz - reach_max, bucket_, gz_),
                         bz1 = clampb(pz + reach_max, bucket_, gz_);
      for (std::int64_t k = bz0; k <= bz1; ++k)
        for (std::int64_t j = by0; j <= by1; ++j)
          for (std::int64_t i = bx0; i <= bx1; ++i)
            for (std::int32_t idx : buckets_[std::size_t((k * gy_ + j) * gx_ + i)]) {
              const Cell& c = cells_[std::size_t(idx)];
              const glm::dvec3 nearest = glm::clamp(c.center, lo, hi);
              const double reach = c.radius + kMargin;
              const glm::dvec3 d = nearest - c.center;
              if (glm::dot(d, d) <= reach * reach) near.push_back(&c);
            }
      // The cells are visited in index order whatever the tile, so sums do not depend on
      // the tiling or the threads.
      std::sort(near.begin(), near.end());
      tile.in_reach.assign(near.size(), 0);
      // Spots whose support (q <= 25) can touch this tile, in cell then spot order.
      tile.spots_near.clear();
      for (std::size_t k = 0; k < near.size(); ++k)
        for (const Spot& spot : near[k]->spots) {
          const double rxy = 5.0 * std::sqrt(spot.vxy), rz = 5.0 * std::sqrt(spot.vz);
          const double dx = std::max({lo.x - spot.pos.x, 0.0, spot.pos.x - hi.x});
          const double dy = std::max({lo.y - spot.pos.y, 0.0, spot.pos.y - hi.y});
          if (dx <= rxy && dy <= rxy && std::abs(pz - spot.pos.z) <= rz)
            tile.spots_near.push_back({&spot, int(k)});
        }
      const std::int64_t tw = tx1 - tx;
      const std::size_t voxels = std::size_t(tw * (ty1 - ty));
      tile.resize(voxels);
      if (near.empty()) {
        std::fill(tile.signal.begin(), tile.signal.begin() + std::ptrdiff_t(voxels), 0.0);
      } else {
        for (std::int64_t y = ty; y < ty1; ++y) {
          row_spots(y, tx, tx1, tile);
          for (std::int64_t x = tx; x < tx1; ++x)
            voxel_terms(x, glm::dvec3(double(x) * sp.x, double(y) * sp.y, pz), tile,
                        std::size_t((y - ty) * tw + (x - tx)));
        }
        signals(tile, voxels);
      }
      // Noise: Poisson-like shot noise (Gaussian of variance lambda) and Gaussian read
      // noise, one Box-Muller pair per voxel from its hash.
      std::size_t i = 0;
      for (std::int64_t y = ty; y < ty1; ++y) {
        const std::uint64_t hy = mix64(std::uint64_t(y) ^ hz);
        for (std::int64_t x = tx; x < tx1; ++x, ++i) {
          const std::uint64_t h = mix64(opt_.seed ^ mix64(std::uint64_t(x) ^ hy));
          tile.u1[i] = std::max(unit_double(h), 1e-300);
          tile.angle[i] = 6.283185307179586 * unit_double(mix64(h));
        }
      }
      batch::log(tile.u1.data(), tile.log_u1.data(), voxels);
      batch::cos(tile.angle.data(), tile.cos_angle.data(), voxels);
      batch::sin(tile.angle.data(), tile.sin_angle.data(), voxels);
      i = 0;
      for (std::int64_t y = ty; y < ty1; ++y)
        for (std::int64_t x = tx; x < tx1; ++x, ++i) {
          const double lambda = kAutofluorescence + kGain * atten * tile.signal[i];
          const double rad = std::sqrt(-2.0 * tile.log_u1[i]);
          const double g1 = rad * tile.cos_angle[i], g2 = rad * tile.sin_angle[i];
          const double counts = kOffset + lambda + std::sqrt(lambda) * g1 + kReadNoise * g2;
          dst[y * opt_.nx + x] = to_count(counts);
        }
    }
  }
}

void SampleStack::slice(std::int64_t z, std::uint16_t* dst) const {
  LFC_CHECK(z >= 0 && z < opt_.nz);
  unsigned n = opt_.threads ? opt_.threads : std::max(1u, std::thread::hardware_concurrency());
  const std::int64_t tiles = (opt_.ny + kSampleTile - 1) / kSampleTile;
  n = unsigned(std::min<std::int64_t>(n, tiles));
  if (n <= 1) {
    render_rows(z, 0, opt_.ny, dst);
    return;
  }
  // Bands of whole rows of tiles per thread.
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < n; ++t) {
    const std::int64_t a = tiles * t / n * kSampleTile,
                       b = std::min(opt_.ny, tiles * (t + 1) / n * kSampleTile);
    if (a < b) pool.emplace_back([=] { render_rows(z, a, b, dst); });
  }
  for (auto& th : pool) th.join();
}

void write_sample_stack(const std::string& path, const SampleOptions& options,
                        const ProgressFn& progress) {
  WriteOptions w;
  w.spacing = options.spacing;
  w.unit = "micron";
  // The writer first: it refuses a stack the disk cannot hold at once, before the colony
  // (seconds to minutes for a large stack) is placed.
  ZStackWriter writer(path, options.nx, options.ny, options.nz, VoxelType::UInt16, w);
  SampleStack stack(
      options, [&](std::int64_t, std::int64_t) { return !progress || progress(0, options.nz); });
  // Slice z is written on a second thread while slice z + 1 is computed: two buffers, and
  // the write of a buffer finishes before it is computed into again.
  const std::size_t voxels = std::size_t(options.nx) * std::size_t(options.ny);
  std::vector<std::uint16_t> computing(voxels), writing(voxels);
  std::future<void> write;  // declared after the buffers: its destructor waits first
  for (std::int64_t z = 0; z < options.nz; ++z) {
    stack.slice(z, computing.data());
    if (write.valid()) write.get();
    std::swap(computing, writing);
    write = std::async(std::launch::async,
                       [&writer, data = writing.data()] { writer.write_slice(data); });
    if (progress && !progress(z + 1, options.nz)) throw Cancelled();
  }
  write.get();
  writer.commit();
}

}  // namespace lfc::io
