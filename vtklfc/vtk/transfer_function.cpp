#include "vtklfc/vtk/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "vtklfc/core/error.h"

namespace lfc::scene {

const char* to_string(Preset preset) {
  switch (preset) {
    case Preset::Grey:
      return "grey";
    case Preset::Green:
      return "green";
    case Preset::Fire:
      return "fire";
    case Preset::Em:
      return "em";
    case Preset::Red:
      return "red";
    case Preset::Blue:
      return "blue";
    case Preset::Magenta:
      return "magenta";
    case Preset::Cyan:
      return "cyan";
  }
  return "?";
}

std::vector<std::string> preset_names() {
  return {"grey", "green", "fire", "em", "red", "blue", "magenta", "cyan"};
}

Preset parse_preset(const std::string& name) {
  if (name == "grey" || name == "gray") return Preset::Grey;
  if (name == "green") return Preset::Green;
  if (name == "fire" || name == "hot") return Preset::Fire;
  if (name == "em") return Preset::Em;
  if (name == "red") return Preset::Red;
  if (name == "blue") return Preset::Blue;
  if (name == "magenta") return Preset::Magenta;
  if (name == "cyan") return Preset::Cyan;
  throw Error("unknown transfer function preset '" + name +
              "' (valid: grey, green, fire, em, red, blue, magenta, cyan)");
}

std::vector<ColorPoint> preset_colors(Preset preset) {
  switch (preset) {
    case Preset::Grey:
    case Preset::Em:
      return {{0.0, 0.0, 0.0, 0.0}, {1.0, 1.0, 1.0, 1.0}};
    case Preset::Green:
      // Like a GFP channel on a confocal display: green, saturating towards white at the top.
      return {{0.0, 0.0, 0.0, 0.0}, {0.75, 0.12, 0.9, 0.15}, {1.0, 0.75, 1.0, 0.7}};
    case Preset::Fire:
      return {{0.0, 0.0, 0.0, 0.0},
              {0.33, 0.75, 0.05, 0.0},
              {0.66, 1.0, 0.65, 0.0},
              {1.0, 1.0, 1.0, 0.9}};
    // Composite channel colours, as Fiji's LUTs: black to the pure colour.
    case Preset::Red:
      return {{0.0, 0.0, 0.0, 0.0}, {1.0, 1.0, 0.0, 0.0}};
    case Preset::Blue:
      return {{0.0, 0.0, 0.0, 0.0}, {1.0, 0.0, 0.3, 1.0}};
    case Preset::Magenta:
      return {{0.0, 0.0, 0.0, 0.0}, {1.0, 1.0, 0.0, 1.0}};
    case Preset::Cyan:
      return {{0.0, 0.0, 0.0, 0.0}, {1.0, 0.0, 1.0, 1.0}};
  }
  return {};
}

double TransferFunction::opacity_at(double t) const {
  t = std::clamp(t, 0.0, 1.0);
  if (t <= opacity_start) return 0.0;
  const double s = (t - opacity_start) / (1.0 - opacity_start);
  return opacity_max * std::pow(s, opacity_gamma);
}

namespace {

constexpr std::int64_t kMaxHistogramSamples = std::int64_t(64) << 20;

/// Calls f(value) for every voxel, or for a spread-out sample of at most
/// kMaxHistogramSamples voxels. The sample jitters inside each stride so that a stride
/// that divides the row length does not read one column only.
template <typename T, typename F>
void for_each_sample(const Volume& volume, F&& f) {
  const T* v = static_cast<const T*>(volume.data());
  const std::int64_t n = volume.grid().voxel_count();
  if (n <= kMaxHistogramSamples) {
    for (std::int64_t i = 0; i < n; ++i) f(v[i]);
    return;
  }
  const std::int64_t stride = (n + kMaxHistogramSamples - 1) / kMaxHistogramSamples;
  std::uint64_t state = 0x9e3779b97f4a7c15ull;
  for (std::int64_t base = 0; base < n; base += stride) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    const std::int64_t i = base + std::int64_t((state >> 33) % std::uint64_t(stride));
    if (i < n) f(v[i]);
  }
}

/// Histogram over `bins` equal bins of [lo, hi]; bin b covers lo + b * width.
struct Histogram {
  std::vector<std::uint64_t> counts;
  double lo = 0.0, width = 1.0;
  std::uint64_t total = 0;

  double bin_value(std::size_t b) const { return lo + double(b) * width; }
  /// Smallest bin value v such that at least `fraction` of the counted voxels in bins
  /// >= first are <= v.
  double percentile(double fraction, std::size_t first = 0) const {
    std::uint64_t in_range = 0;
    for (std::size_t b = first; b < counts.size(); ++b) in_range += counts[b];
    if (in_range == 0) return bin_value(counts.size() - 1);
    const double target = std::max(1.0, std::ceil(fraction * double(in_range)));
    std::uint64_t acc = 0;
    for (std::size_t b = first; b < counts.size(); ++b) {
      acc += counts[b];
      if (double(acc) >= target) return bin_value(b);
    }
    return bin_value(counts.size() - 1);
  }
  std::size_t bin_of(double value) const {
    const double b = std::floor((value - lo) / width);
    return std::size_t(std::clamp(b, 0.0, double(counts.size() - 1)));
  }
};

template <typename T>
Histogram histogram_of(const Volume& volume) {
  const Volume::Range range = volume.value_range();
  Histogram h;
  constexpr bool small_int = std::is_integral_v<T> && sizeof(T) <= 2;
  std::size_t bins = 65536;
  if (small_int) {
    // One bin per integer value between min and max: exact percentiles.
    bins = std::size_t(range.max - range.min) + 1;
    h.lo = range.min;
    h.width = 1.0;
  } else {
    h.lo = range.min;
    h.width = range.max > range.min ? (range.max - range.min) / double(bins - 1) : 1.0;
  }
  h.counts.assign(bins, 0);
  const double lo = h.lo, inv_width = 1.0 / h.width;
  const double last = double(bins - 1);
  std::uint64_t total = 0;
  for_each_sample<T>(volume, [&](T value) {
    const double x = double(value);
    if (std::isnan(x)) return;
    const double b = std::min(last, std::floor((x - lo) * inv_width));
    ++h.counts[std::size_t(b < 0.0 ? 0.0 : b)];
    ++total;
  });
  h.total = total;
  return h;
}

Histogram histogram(const Volume& volume) {
  switch (volume.type()) {
    case VoxelType::UInt8:
      return histogram_of<std::uint8_t>(volume);
    case VoxelType::Int8:
      return histogram_of<std::int8_t>(volume);
    case VoxelType::UInt16:
      return histogram_of<std::uint16_t>(volume);
    case VoxelType::Int16:
      return histogram_of<std::int16_t>(volume);
    case VoxelType::UInt32:
      return histogram_of<std::uint32_t>(volume);
    case VoxelType::Int32:
      return histogram_of<std::int32_t>(volume);
    case VoxelType::Float32:
      return histogram_of<float>(volume);
  }
  throw Error("percentile window: unknown voxel type");
}

}  // namespace

Window percentile_window(const Volume& volume, double lo_percent, double hi_percent) {
  LFC_CHECK_MSG(lo_percent >= 0.0 && lo_percent < hi_percent && hi_percent <= 100.0,
                "percentile window " << lo_percent << " - " << hi_percent << " %");
  const Histogram h = histogram(volume);
  const Volume::Range range = volume.value_range();
  Window w;
  w.lo = h.percentile(lo_percent / 100.0);
  w.hi = h.percentile(hi_percent / 100.0);
  if (w.hi <= w.lo) {
    // Mostly dark: the window's top comes from the voxels that are brighter than its bottom.
    const std::size_t above = h.bin_of(w.lo) + 1;
    if (above < h.counts.size()) w.hi = h.percentile(hi_percent / 100.0, above);
    if (w.hi <= w.lo) w.hi = range.max;
  }
  if (w.hi <= w.lo) w.hi = w.lo + 1.0;  // constant volume: nothing stands out
  return w;
}

TransferFunction default_transfer_function(const Volume& volume, Preset preset) {
  TransferFunction tf;
  tf.preset = preset;
  tf.window = percentile_window(volume);
  return tf;
}

}  // namespace lfc::scene
