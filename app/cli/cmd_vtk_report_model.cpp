// `lfcvr report`: summaries, stability and the Pareto front of measured frames, and the
// report model as summary.json (report_model.h). No command is registered here.
#include <algorithm>
#include <cmath>

#include "app/cli/report_model.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/stats.h"

namespace lfcvr::report {

namespace {


// Below the preview when more than this under its SSIM (the project's 0.01 convention).
constexpr double kBelowPreview = 0.01;

// `object`: on the object SSIM instead of the frame SSIM.
Stability stability_of(const Method& m, const Method* preview, double fps, bool object) {
  const auto q = [object](const FrameScore& f) { return object ? f.ssim_object : f.ssim; };
  Stability s;
  s.min_ssim = 1e300;
  for (std::size_t i = 0; i < m.frames.size(); ++i)
    if (q(m.frames[i]) < s.min_ssim) s.min_ssim = q(m.frames[i]), s.worst_frame = i;
  if (m.frames.empty()) s.min_ssim = 0;
  const auto floor_at = [&](std::size_t i) {
    return preview && i < preview->frames.size() ? q(preview->frames[i]) - kBelowPreview : -1e300;
  };
  std::size_t below = 0;
  for (std::size_t i = 0; i < m.frames.size(); ++i)
    if (q(m.frames[i]) < floor_at(i)) ++below;
  s.seconds_below_preview = double(below) / fps;
  s.frames_to_recover = 0;
  if (!m.frames.empty() && q(m.frames[s.worst_frame]) < floor_at(s.worst_frame)) {
    s.frames_to_recover = -1;
    for (std::size_t i = s.worst_frame + 1; i < m.frames.size(); ++i)
      if (q(m.frames[i]) >= floor_at(i)) {
        s.frames_to_recover = int(i - s.worst_frame);
        break;
      }
  }
  return s;
}

}  // namespace

void summarize(TraceResult& t, const std::string& preview_id) {
  const Method* preview = nullptr;
  for (const Method& m : t.methods)
    if (m.id == preview_id && !m.failed) preview = &m;
  for (Method& m : t.methods) {
    if (m.failed || m.frames.empty()) continue;
    std::vector<double> ms;
    double s = 0, so = 0;
    m.min_ssim = 1.0;
    for (double& v : m.share) v = 0;
    m.pages_rendered = m.pages_uploaded = 0;
    for (const FrameScore& f : m.frames) {
      ms.push_back(f.ms);
      s += f.ssim;
      so += f.ssim_object;
      m.min_ssim = std::min(m.min_ssim, f.ssim);
      m.share[0] += f.full;
      m.share[1] += f.light_field;
      m.share[2] += f.fallback;
      m.share[3] += f.preview;
      m.pages_rendered += f.pages_rendered;
      m.pages_uploaded += f.pages_uploaded;
    }
    const double n = double(m.frames.size());
    m.mean_ssim = s / n;
    m.mean_ssim_object = so / n;
    for (double& v : m.share) v /= n;
    m.median_ms = lfc::percentile(ms, 0.5);
    m.mean_ms = 0;
    for (double v : ms) m.mean_ms += v / n;
    m.p95_ms = lfc::percentile(ms, 0.95);
    if (m.family != "vtk-full") {
      m.has_stability = true;
      m.stability = stability_of(m, m.id == preview_id ? nullptr : preview, t.fps, false);
      m.stability_object = stability_of(m, m.id == preview_id ? nullptr : preview, t.fps, true);
    }
  }
}

std::vector<bool> pareto_front(const TraceResult& t) {
  std::vector<bool> front(t.methods.size(), false);
  for (std::size_t i = 0; i < t.methods.size(); ++i) {
    const Method& a = t.methods[i];
    if (a.failed || a.frames.empty()) continue;
    bool dominated = false;
    for (std::size_t j = 0; j < t.methods.size() && !dominated; ++j) {
      const Method& b = t.methods[j];
      if (j == i || b.failed || b.frames.empty()) continue;
      dominated = b.mean_ms <= a.mean_ms && b.mean_ssim >= a.mean_ssim &&
                  (b.mean_ms < a.mean_ms || b.mean_ssim > a.mean_ssim);
    }
    front[i] = !dominated;
  }
  return front;
}

nlohmann::json to_json(const Report& r) {
  nlohmann::json j;
  j["title"] = r.title;
  j["stack"] = {{"path", r.stack.path},
                {"shape", r.stack.shape},
                {"type", r.stack.type},
                {"spacing", r.stack.spacing},
                {"value_range", r.stack.value_range},
                {"histogram_x", r.stack.histogram_x},
                {"histogram_count", r.stack.histogram_count}};
  j["machine"] = r.machine;
  j["settings"] = r.settings;
  j["commit"] = r.commit;
  j["command_line"] = r.command_line;
  j["date"] = r.date;
  j["run_seconds"] = r.run_seconds;
  j["ssim"] = r.ssim_variant;
  j["default_method"] = r.default_method;
  nlohmann::json traces = nlohmann::json::array();
  for (const TraceResult& t : r.traces) {
    nlohmann::json tj = {{"name", t.name},     {"description", t.description}, {"source", t.source},
                         {"fps", t.fps},       {"frames", t.frames},           {"main", t.main},
                         {"failed", t.failed}, {"failure", t.failure}};
    nlohmann::json ms = nlohmann::json::array();
    for (const Method& m : t.methods) {
      nlohmann::json mj = {{"id", m.id},
                           {"family", m.family},
                           {"label", m.label},
                           {"timing", m.timing},
                           {"failed", m.failed},
                           {"failure", m.failure},
                           {"frames", m.frames.size()}};
      if (!m.failed) {
        mj["mean_ssim"] = m.mean_ssim;
        mj["mean_ssim_object"] = m.mean_ssim_object;
        mj["min_ssim"] = m.min_ssim;
        mj["median_ms"] = m.median_ms;
        mj["mean_ms"] = m.mean_ms;
        mj["p95_ms"] = m.p95_ms;
        if (m.family == "lfcvr")
          mj["sources"] = {{"full_volume", m.share[0]},
                           {"light_field", m.share[1]},
                           {"fallback", m.share[2]},
                           {"preview", m.share[3]}};
        if (m.family == "lfcvr")
          mj["pages"] = {{"rendered_idle", m.pages_rendered}, {"uploaded", m.pages_uploaded}};
        const auto stab = [](const Stability& s) {
          return nlohmann::json{{"min_ssim", s.min_ssim},
                                {"worst_frame", s.worst_frame},
                                {"seconds_below_preview", s.seconds_below_preview},
                                {"frames_to_recover", s.frames_to_recover}};
        };
        if (m.has_stability) {
          mj["stability"] = stab(m.stability);
          mj["stability_object"] = stab(m.stability_object);
        }
        if (!m.worst_images.empty()) mj["worst_images"] = m.worst_images;
      }
      ms.push_back(mj);
    }
    tj["methods"] = ms;
    traces.push_back(tj);
  }
  j["traces"] = traces;
  nlohmann::json sw = nlohmann::json::array();
  for (const CameraPoint& p : r.sweep) {
    nlohmann::json pj = {{"cameras", p.cameras}, {"failed", p.failed}, {"failure", p.failure}};
    if (!p.failed) {
      pj.update({{"pages", p.pages},
                 {"stored", p.stored},
                 {"empty", p.empty},
                 {"bytes", p.bytes},
                 {"build_seconds", p.build_s},
                 {"mean_ssim", p.mean_ssim},
                 {"mean_ssim_object", p.mean_ssim_object},
                 {"min_ssim", p.min_ssim},
                 {"median_ms", p.median_ms}});
    }
    sw.push_back(pj);
  }
  j["camera_sweep"] = sw;
  return j;
}

Report report_from_json(const nlohmann::json& j, const std::string& source) {
  try {
    Report r;
    r.title = j.at("title").get<std::string>();
    const auto& s = j.at("stack");
    r.stack.path = s.at("path").get<std::string>();
    r.stack.shape = s.at("shape").get<std::string>();
    r.stack.type = s.at("type").get<std::string>();
    r.stack.spacing = s.at("spacing").get<std::string>();
    r.machine = nlohmann::ordered_json::parse(j.at("machine").dump());
    r.settings = nlohmann::ordered_json::parse(j.at("settings").dump());
    r.commit = j.at("commit").get<std::string>();
    r.command_line = j.at("command_line").get<std::string>();
    r.date = j.at("date").get<std::string>();
    r.run_seconds = j.at("run_seconds").get<double>();
    r.default_method = j.value("default_method", "");
    for (const auto& tj : j.at("traces")) {
      TraceResult t;
      t.name = tj.at("name").get<std::string>();
      t.description = tj.value("description", "");
      t.frames = tj.at("frames").get<std::size_t>();
      t.main = tj.value("main", false);
      t.failed = tj.value("failed", false);
      t.failure = tj.value("failure", "");
      for (const auto& mj : tj.at("methods")) {
        Method m;
        m.id = mj.at("id").get<std::string>();
        m.family = mj.at("family").get<std::string>();
        m.label = mj.at("label").get<std::string>();
        m.failed = mj.at("failed").get<bool>();
        m.failure = mj.value("failure", "");
        if (!m.failed) {
          m.mean_ssim = mj.at("mean_ssim").get<double>();
          m.mean_ssim_object = mj.at("mean_ssim_object").get<double>();
          m.min_ssim = mj.at("min_ssim").get<double>();
          m.median_ms = mj.at("median_ms").get<double>();
          m.mean_ms = mj.value("mean_ms", m.median_ms);
          m.p95_ms = mj.at("p95_ms").get<double>();
          if (mj.contains("stability")) {
            m.has_stability = true;
            const auto& st = mj["stability"];
            m.stability.min_ssim = st.at("min_ssim").get<double>();
            m.stability.seconds_below_preview = st.at("seconds_below_preview").get<double>();
            m.stability.frames_to_recover = st.at("frames_to_recover").get<int>();
            if (mj.contains("stability_object")) {
              const auto& so = mj["stability_object"];
              m.stability_object.min_ssim = so.at("min_ssim").get<double>();
              m.stability_object.seconds_below_preview =
                  so.at("seconds_below_preview").get<double>();
              m.stability_object.frames_to_recover = so.at("frames_to_recover").get<int>();
            }
          }
        }
        t.methods.push_back(std::move(m));
      }
      r.traces.push_back(std::move(t));
    }
    for (const auto& pj : j.at("camera_sweep")) {
      CameraPoint p;
      p.cameras = pj.at("cameras").get<std::uint32_t>();
      p.failed = pj.at("failed").get<bool>();
      p.failure = pj.value("failure", "");
      if (!p.failed) {
        p.stored = pj.at("stored").get<std::uint64_t>();
        p.bytes = pj.at("bytes").get<std::uint64_t>();
        p.build_s = pj.at("build_seconds").get<double>();
        p.mean_ssim = pj.at("mean_ssim").get<double>();
      }
      r.sweep.push_back(p);
    }
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw lfc::Error(source + ": not a report's summary.json (" + e.what() + ")");
  }
}

void ssim_colour(double v, std::uint8_t rgb[3]) {
  // Viridis-like stops: perceptually ordered, readable by colour-blind readers.
  static const double stops[5][3] = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  v = std::isfinite(v) ? std::clamp(v, 0.0, 1.0) : 0.0;
  const double p = v * 4.0;
  const int k = std::min(3, int(p));
  const double t = p - k;
  for (int c = 0; c < 3; ++c)
    rgb[c] = std::uint8_t(std::lround(stops[k][c] + t * (stops[k + 1][c] - stops[k][c])));
}

}  // namespace lfcvr::report
