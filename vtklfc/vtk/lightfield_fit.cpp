#include "vtklfc/vtk/lightfield_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <queue>
#include <set>
#include <utility>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/vtk/lightfield_views.h"
#include "vtklfc/vtk/offscreen_renderer.h"

namespace lfc::scene {

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The step's views: eyes spread over azimuth (two elevations), each moved to the point
/// between cameras nearest it.
std::vector<ViewParams> views_between(const LightField& lf, const FitOptions& o) {
  std::vector<ViewParams> out;
  const glm::dvec3 c = lf.bounds().center();
  for (int i = 0; i < o.views; ++i) {
    const double az = 17.0 + 360.0 * i / o.views;
    const double el = i % 2 ? -25.0 : 35.0;
    const glm::dvec3 eye = c + double(lf.surface().radius) * orbit_direction(az, el);
    ViewParams v = view_from_eye(lf, point_between_cameras(lf, eye), o.spec.default_view);
    v.aperture = o.aperture;
    out.push_back(v);
  }
  return out;
}

/// A light field to try: its size predicted from a step already measured.
struct Candidate {
  std::uint32_t cameras = 0, slabs = 1;
  double predicted_bytes = 0.0;
  /// The step whose slabs it doubles: its score (-1: a camera doubling) and its bytes.
  double parent_score = -1.0, parent_bytes = 0.0;
  /// A camera doubling: 1 - its parent's score (measured or predicted; -1: none) and how
  /// much the doubling before it divided that error (-1: not known yet).
  double parent_error = -1.0, error_ratio = -1.0;
  /// The error this doubling is predicted to leave (-1: no prediction).
  double predicted_error() const {
    if (parent_error <= 0.0 || error_ratio <= 0.0) return -1.0;
    return parent_error * std::clamp(error_ratio, kMinErrorRatio, kMaxErrorRatio);
  }
  // Error ratios of a camera doubling measured 0.56-0.78 (docs/lightfield.md); clamped so
  // that one noisy pair predicts neither a leap nor a standstill.
  static constexpr double kMinErrorRatio = 0.3, kMaxErrorRatio = 0.95;
  // Smallest predicted first; on a tie fewer slabs (fewer images per camera), then fewer
  // cameras.
  bool operator>(const Candidate& o) const {
    if (predicted_bytes != o.predicted_bytes) return predicted_bytes > o.predicted_bytes;
    if (slabs != o.slabs) return slabs > o.slabs;
    return cameras > o.cameras;
  }
};

}  // namespace

const FitStep& chosen_step(const std::vector<FitStep>& steps) {
  for (const FitStep& s : steps)
    if (s.chosen) return s;
  throw Error("fit: no step chosen");
}

std::vector<FitStep> fit_light_field(std::shared_ptr<VolumeScene> scene, const FitOptions& o,
                                     const std::function<void(const FitStep&)>& log,
                                     RenderedLightField* chosen) {
  LFC_CHECK_MSG(o.target_ssim > 0.0 && o.target_ssim < 1.0,
                "fit: target SSIM " << o.target_ssim << " (0 to 1)");
  LFC_CHECK_MSG(o.first_cameras >= 12 && o.max_cameras >= o.first_cameras,
                "fit: cameras " << o.first_cameras << " to " << o.max_cameras);
  const int width = o.spec.viewport_width, height = o.spec.viewport_height;
  LFC_CHECK_MSG(o.views >= 1 && width >= 11 && height >= 11, "fit: views or viewport");
  const std::uint32_t first_slabs = std::max(1u, o.spec.slabs);
  const std::uint32_t max_slabs = std::max(first_slabs, o.max_slabs);
  LFC_CHECK_MSG(max_slabs <= kMaxDepthSlabs,
                "fit: at most " << kMaxDepthSlabs << " depth slabs, not " << max_slabs);
  std::string why;
  LFC_CHECK_MSG(!o.depth || scene->depth_supported(&why), why);
  LFC_CHECK_MSG(o.depth || max_slabs == 1, "fit: depth slabs need depth-aware sampling");
  std::unique_ptr<DepthRenderer> depth;
  if (o.depth)
    depth = std::make_unique<DepthRenderer>(scene->volume(), scene->opacity_table(),
                                            o.depth_options);
  OffscreenRenderer reference(scene, o.mapper);

  // One candidate built and scored.
  auto evaluate = [&](const Candidate& c, RenderedLightField& built) {
    LightFieldSpec spec = o.spec;
    spec.camera_count = c.cameras;
    spec.slabs = c.slabs;
    FitStep st;
    st.cameras = c.cameras;
    st.slabs = c.slabs;
    const auto t0 = std::chrono::steady_clock::now();
    built = render_light_field(scene, build_light_field(scene->volume().grid(), spec), o.mapper,
                               o.render);
    if (depth) {
      DepthField field = render_depth_field(*depth, built.lf, o.threads);
      st.depth_bytes = field.bytes();
      set_depth_ranges(field, built.lf);
      built.fallback.set_depth(std::move(field));
    }
    st.build_seconds = since(t0);
    st.pages = built.lf.layout().page_count();
    st.stored_pages = built.pages.stored_count();
    st.stored_bytes = built.pages.stored_bytes();
    CpuRenderOptions cpu;
    cpu.threads = o.threads;
    st.min_ssim = st.min_object = 1.0;
    const std::vector<ViewParams> views = views_between(built.lf, o);
    for (const ViewParams& v : views) {
      ViewParams rv = v;
      rv.aperture = 0.0;
      const ImageRGBA8 ref =
          reference.render(make_pinhole(rv, built.lf.bounds(), width, height),
                           RenderQuality::full());
      LightFieldFrame frame;
      render_view_cpu(built.lf, v, width, height, built.pages.table_view(),
                      built.fallback.view(), frame, 16, cpu);
      const SsimResult s = ssim(frame.colour, ref, glm::vec3(0.f));
      st.mean_ssim += s.mean / double(views.size());
      st.mean_object += s.object_mean / double(views.size());
      st.min_ssim = std::min(st.min_ssim, s.mean);
      st.min_object = std::min(st.min_object, s.object_mean);
    }
    return st;
  };
  auto score = [&](const FitStep& s) { return o.object ? s.mean_object : s.mean_ssim; };

  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> queue;
  std::set<std::pair<std::uint32_t, std::uint32_t>> queued;  // (cameras, slabs)
  auto push = [&](const Candidate& c) {
    if (queued.insert({c.cameras, c.slabs}).second) queue.push(c);
  };
  push({o.first_cameras, first_slabs, 0.0});
  bool slabs_pay = max_slabs > first_slabs;
  double slab_ratio = 1.7;  // stored bytes of a slab doubling, until one is measured
  std::vector<FitStep> steps;
  std::size_t best = 0;  // of the steps built
  bool have_best = false;
  RenderedLightField best_built, built;
  // A camera doubling predicted to stay short of the target by more than this is not built
  // (the error of the doubling before it, divided as that one divided it): building every
  // candidate in full made the synthetic stack's fit take 11 minutes. The margin is wide
  // because the ratio is not constant at small counts (golgi at 160 x 160: 0.88 from 32 to
  // 64 cameras, then 0.36).
  constexpr double kSkipMargin = 0.02;
  bool have_skipped = false;
  Candidate best_skipped;
  // The last step built (in `built`), if it scores best so far, becomes the best.
  auto keep_if_best = [&](const FitStep& st) {
    if (have_best && !(score(st) > score(steps[best]))) return;
    best = steps.size() - 1;
    have_best = true;
    std::swap(best_built, built);
  };
  // The camera doubling of `c` (stored bytes `bytes`, measured or predicted), whose error
  // 1 - score is predicted from `error` and `ratio` (-1: not known).
  auto push_camera_doubling = [&](const Candidate& c, double bytes, double error, double ratio) {
    if (c.cameras >= o.max_cameras) return;
    const std::uint32_t n = std::min(o.max_cameras, 2 * c.cameras);
    Candidate next{n, c.slabs, bytes * double(n) / double(c.cameras)};
    next.parent_error = error;
    next.error_ratio = ratio;
    push(next);
  };
  while (!queue.empty()) {
    const Candidate c = queue.top();
    queue.pop();
    if (c.slabs > first_slabs && !slabs_pay) continue;  // queued before slabs stopped paying
    const double predicted_error = c.predicted_error();
    if (predicted_error > 0.0 && 1.0 - predicted_error < o.target_ssim - kSkipMargin) {
      FitStep st;
      st.cameras = c.cameras;
      st.slabs = c.slabs;
      st.skipped = true;
      st.predicted_ssim = 1.0 - predicted_error;
      steps.push_back(st);
      if (log) log(st);
      if (!have_skipped || predicted_error < best_skipped.predicted_error()) best_skipped = c;
      have_skipped = true;
      // The next doubling, predicted the same way.
      push_camera_doubling(c, c.predicted_bytes, predicted_error, c.error_ratio);
      continue;
    }
    FitStep st = evaluate(c, built);
    if (predicted_error > 0.0) st.predicted_ssim = 1.0 - predicted_error;
    const double bytes = double(std::max<std::uint64_t>(1, st.stored_bytes + st.depth_bytes));
    st.reached = score(st) >= o.target_ssim;
    if (c.parent_score >= 0.0) {
      slab_ratio = bytes / c.parent_bytes;
      if (score(st) - c.parent_score < o.min_slab_gain) slabs_pay = false;
    }
    steps.push_back(st);
    if (log) log(st);
    if (st.reached) {
      best = steps.size() - 1;
      have_best = true;
      best_built = std::move(built);
      break;
    }
    keep_if_best(st);
    const double error = 1.0 - score(st);
    push_camera_doubling(c, bytes, error,
                         c.parent_error > 0.0 && error > 0.0 ? error / c.parent_error : -1.0);
    if (slabs_pay && 2 * c.slabs <= max_slabs)
      push({c.cameras, 2 * c.slabs, bytes * slab_ratio, score(st), bytes});
  }
  // Nothing reached the target: the caps came first. The light field predicted best of the
  // skipped ones (the largest) is built after all when it may beat every one built, so
  // that the choice is what building everything would have chosen.
  if ((!have_best || !steps[best].reached) && have_skipped &&
      (!have_best || 1.0 - best_skipped.predicted_error() > score(steps[best]))) {
    Candidate c = best_skipped;
    FitStep st = evaluate(c, built);
    st.reached = score(st) >= o.target_ssim;
    steps.push_back(st);
    if (log) log(st);
    keep_if_best(st);
  }
  LFC_CHECK_MSG(have_best, "fit: no light field built");
  steps[best].chosen = true;
  if (chosen) *chosen = std::move(best_built);
  return steps;
}

}  // namespace lfc::scene
