// `lfcvr report`: report.html from the report model (report_model.h): one self-contained
// page, charts as inline SVG (vtklfc/io/svg_chart.h), images as data: URIs. Only measured
// figures appear; a failed method shows its reason instead. No command is registered here.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "app/cli/report_model.h"
#include "vtklfc/core/atomic_file.h"
#include "vtklfc/io/html_page.h"
#include "vtklfc/io/svg_chart.h"

namespace lfcvr::report {

namespace {

using lfc::io::Chart;
using lfc::io::ChartSeries;
using lfc::io::SeriesStyle;
using lfc::io::xml_escape;

std::string fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string td(const std::string& text, bool number = false) {
  return std::string(number ? "<td class=\"num\">" : "<td>") + xml_escape(text) + "</td>";
}

std::string kv_table(const nlohmann::ordered_json& j) {
  std::string h = "<table>";
  for (auto it = j.begin(); it != j.end(); ++it)
    h += "<tr><th>" + xml_escape(it.key()) + "</th>" +
         td(it->is_string() ? it->get<std::string>() : it->dump()) + "</tr>";
  return h + "</table>\n";
}

const char* kFamilyColour(const std::string& family) {
  if (family == "vtk-full") return "#000000";
  if (family == "vtk-preview") return "#d62728";
  if (family == "light-field") return "#7f7f7f";
  return "#1f77b4";
}

const Method* find(const TraceResult& t, const std::string& id) {
  for (const Method& m : t.methods)
    if (m.id == id && !m.failed) return &m;
  return nullptr;
}

std::string failed_list(const TraceResult& t) {
  std::string h;
  for (const Method& m : t.methods)
    if (m.failed)
      h += "<p class=\"failed\">" + xml_escape(m.label) + " failed: " + xml_escape(m.failure) +
           " (no figures of it are shown)</p>\n";
  return h;
}

// ------------------------------------------------------------------ sections

std::string stack_section(const Report& r) {
  std::string h = "<h2 id=\"stack\">Stack</h2>\n<div class=\"flex\"><table>";
  h += "<tr><th>file</th>" + td(r.stack.path) + "</tr>";
  h += "<tr><th>shape</th>" + td(r.stack.shape) + "</tr>";
  h += "<tr><th>type</th>" + td(r.stack.type) + "</tr>";
  h += "<tr><th>spacing</th>" + td(r.stack.spacing) + "</tr>";
  h += "<tr><th>values</th>" + td(r.stack.value_range) + "</tr></table>\n";
  Chart c;
  c.title = "Histogram of voxel values";
  c.x_label = "value";
  c.y_label = "voxels";
  c.log_y = true;
  c.width = 640;
  c.height = 280;
  c.legend = false;
  ChartSeries s;
  s.x = r.stack.histogram_x;
  s.y = r.stack.histogram_count;
  s.style = SeriesStyle::Bars;
  s.color = "#2ca02c";
  c.series.push_back(s);
  return h + lfc::io::chart_svg(c) + "</div>\n";
}

std::string pareto_section(const Report& r, const TraceResult& t) {
  std::string h = "<h2 id=\"speed\">Speed against accuracy</h2>\n";
  h += "<p class=\"note\">Main trace (" + xml_escape(t.description) + ", " +
       std::to_string(t.frames) +
       " frames). Every method and setting is a point: mean frame time (log axis; the interval of "
       "the average frame rate, rests included) against mean SSIM versus VTK full resolution of "
       "the same view. The dashed line is the Pareto front: no "
       "other point is both faster and more accurate. Frame times are this machine's, measured "
       "side by side in one run.</p>\n";
  if (t.failed) return h + "<p class=\"failed\">" + xml_escape(t.failure) + "</p>\n";
  const std::vector<bool> front = pareto_front(t);
  Chart c;
  c.title = "Mean SSIM against frame time";
  c.x_label = "mean frame time, ms";
  c.y_label = "mean SSIM vs full resolution";
  c.log_x = true;
  c.width = 1000;
  c.height = 520;
  for (const char* fam : {"vtk-full", "vtk-preview", "light-field", "lfcvr"}) {
    ChartSeries s;
    s.name = std::string(fam) == "vtk-full"      ? "VTK full resolution"
             : std::string(fam) == "vtk-preview" ? "VTK preview"
             : std::string(fam) == "light-field" ? "light field alone"
                                                 : "LFCVR loop";
    s.style = SeriesStyle::Points;
    s.color = kFamilyColour(fam);
    for (const Method& m : t.methods)
      if (!m.failed && m.family == fam) {
        s.x.push_back(m.mean_ms);
        s.y.push_back(m.mean_ssim);
        s.point_labels.push_back(m.id);
      }
    c.series.push_back(s);
  }
  ChartSeries f;
  f.name = "Pareto front";
  f.dashed = true;
  f.color = "#555555";
  std::vector<std::pair<double, double>> pts;
  for (std::size_t i = 0; i < t.methods.size(); ++i)
    if (front[i]) pts.push_back({t.methods[i].mean_ms, t.methods[i].mean_ssim});
  std::sort(pts.begin(), pts.end());
  for (const auto& p : pts) f.x.push_back(p.first), f.y.push_back(p.second);
  c.series.push_back(f);
  h += lfc::io::chart_svg(c);
  h += "<table><tr><th>method</th><th>front</th><th>mean ms</th><th>median ms</th><th>p95 "
       "ms</th><th>mean SSIM</th>"
       "<th>mean object SSIM</th><th>min SSIM</th><th>frame time is</th></tr>\n";
  std::vector<std::size_t> order(t.methods.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return t.methods[x].failed != t.methods[y].failed ? !t.methods[x].failed
                                                      : t.methods[x].mean_ms < t.methods[y].mean_ms;
  });
  for (std::size_t i : order) {
    const Method& m = t.methods[i];
    if (m.failed) {
      h += "<tr><td>" + xml_escape(m.label) +
           "</td><td colspan=\"8\" class=\"failed\">failed: " + xml_escape(m.failure) +
           "</td></tr>\n";
      continue;
    }
    h += std::string(front[i] ? "<tr class=\"front\">" : "<tr>") + td(m.label) +
         td(front[i] ? "yes" : "") + td(fmt(m.mean_ms, 2), true) + td(fmt(m.median_ms, 2), true) +
         td(fmt(m.p95_ms, 2), true) + td(fmt(m.mean_ssim, 4), true) +
         td(fmt(m.mean_ssim_object, 4), true) + td(fmt(m.min_ssim, 4), true) + td(m.timing) +
         "</tr>\n";
  }
  return h + "</table>\n";
}

std::string over_time_charts(const Report& r, const TraceResult& t) {
  if (t.failed) return "<p class=\"failed\">" + xml_escape(t.failure) + "</p>\n";
  const Method* def = find(t, r.default_method);
  // Idle gaps: where the default LFCVR run rested.
  std::vector<lfc::io::ChartBand> bands;
  if (def)
    for (std::size_t i = 0; i < def->frames.size(); ++i)
      if (def->frames[i].resting) {
        const double t0 = def->frames[i].time_s, t1 = t0 + 1.0 / t.fps;
        if (!bands.empty() && std::abs(bands.back().x1 - t0) < 1e-9)
          bands.back().x1 = t1;
        else
          bands.push_back({t0, t1, "#e6e6e6"});
      }
  Chart c;
  c.title = "SSIM per frame: " + t.name;
  c.x_label = "trace time, s";
  c.y_label = "SSIM vs full resolution";
  c.width = 1000;
  c.height = 360;
  c.bands = bands;
  c.band_label = "rest (idle)";
  int k = 0;
  for (const Method& m : t.methods) {
    if (m.failed || m.family == "vtk-full") continue;
    ChartSeries s;
    s.name = m.id;
    s.color = m.family == "vtk-preview"   ? (k % 2 ? "#ff9896" : "#d62728")
              : m.family == "light-field" ? "#7f7f7f"
                                          : lfc::io::chart_color(k + 2);
    if (m.family == "lfcvr") ++k;
    s.dashed = m.family != "lfcvr";
    s.line_width = m.id == r.default_method ? 2.5 : 1.3;
    for (const FrameScore& f : m.frames) s.x.push_back(f.time_s), s.y.push_back(f.ssim);
    c.series.push_back(std::move(s));
  }
  std::string h = lfc::io::chart_svg(c);
  if (def) {
    Chart a;
    a.title = "Source mix of " + def->label + " (share of the frame's object pixels)";
    a.x_label = "trace time, s";
    a.y_label = "share";
    a.width = 1000;
    a.height = 220;
    a.y_range = std::make_pair(0.0, 1.0);
    a.bands = bands;
    a.band_label = "rest (idle)";
    const char* names[] = {"full volume", "cached light field", "fallback", "preview"};
    const char* colours[] = {"#2ca02c", "#9e9e9e", "#1f77b4", "#d62728"};
    for (int s = 0; s < 4; ++s) {
      ChartSeries area;
      area.name = names[s];
      area.color = colours[s];
      area.style = SeriesStyle::StackedArea;
      for (const FrameScore& f : def->frames) {
        area.x.push_back(f.time_s);
        const double v[] = {f.full, f.light_field, f.fallback, f.preview};
        area.y.push_back(v[s]);
      }
      a.series.push_back(std::move(area));
    }
    h += lfc::io::chart_svg(a);
  }
  return h + failed_list(t);
}

std::string colour_bar() {
  // The SSIM map's scale, as the map is coloured (ssim_colour).
  std::string h =
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"60\" height=\"230\" "
      "font-family=\"sans-serif\" font-size=\"11\"><defs><linearGradient id=\"ssimbar\" "
      "x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">";
  for (int i = 0; i <= 10; ++i) {
    std::uint8_t rgb[3];
    ssim_colour(i / 10.0, rgb);
    char stop[96];
    std::snprintf(stop, sizeof stop, "<stop offset=\"%.1f\" stop-color=\"rgb(%d,%d,%d)\"/>",
                  i / 10.0, rgb[0], rgb[1], rgb[2]);
    h += stop;
  }
  h += "</linearGradient></defs><rect x=\"4\" y=\"10\" width=\"18\" height=\"200\" "
       "fill=\"url(#ssimbar)\" "
       "stroke=\"#555\"/>";
  for (int i = 0; i <= 4; ++i) {
    const double y = 210 - 50.0 * i;
    char t[160];
    std::snprintf(t, sizeof t, "<text x=\"26\" y=\"%.0f\">%s</text>", y + 4,
                  i == 0 ? "&#8804;0" : fmt(i / 4.0, 2).c_str());
    h += t;
  }
  return h + "<text x=\"2\" y=\"226\">SSIM</text></svg>";
}

std::string triplet(const std::string& dir, const Method& m) {
  if (m.worst_images.size() != 3) return "";
  const char* captions[] = {"reference (VTK full resolution)", "method", "SSIM map"};
  // (cropped to the object with a margin, see cmd_vtk_report.cpp save_worst)
  std::string h = "<h4>" + xml_escape(m.label) + ": worst frame " +
                  std::to_string(m.stability.worst_frame) + ", SSIM " +
                  fmt(m.stability.min_ssim, 4) +
                  " (cropped to the object)</h4>\n<div class=\"triplet\">";
  for (int i = 0; i < 3; ++i)
    h += "<figure><img alt=\"" + std::string(captions[i]) + "\" src=\"" +
         lfc::io::file_data_uri(dir + "/" + m.worst_images[i]) + "\"><figcaption>" + captions[i] +
         "</figcaption></figure>";
  return h + colour_bar() + "</div>\n";
}

std::string stability_section(const Report& r, const std::string& dir) {
  std::string h = "<h2 id=\"stability\">Stability where methods fail</h2>\n";
  h += "<p class=\"note\">Per trace and method: the minimum SSIM, the time spent more than 0.01 "
       "below the SSIM of the VTK preview of the same frame, and the frames from the worst frame "
       "until the method is back within 0.01 of the preview (0: it never fell below; \"not within "
       "the trace\": it did not recover); each over the frame and over the object's footprint "
       "(frame / object: a small object on black compresses the frame SSIM towards 1). Every run "
       "starts cold (empty cache, nothing rendered): the first frames of each trace are a cold "
       "start.</p>\n";
  for (const TraceResult& t : r.traces) {
    h += "<h3 id=\"trace-" + xml_escape(t.name) + "\">" + xml_escape(t.name) + ": " +
         xml_escape(t.description) + "</h3>\n<p class=\"note\">" + std::to_string(t.frames) +
         " frames at " + fmt(t.fps, 0) + " fps; " + xml_escape(t.source) + "</p>\n";
    if (!t.main) h += over_time_charts(r, t);
    if (t.failed) continue;
    h += "<table><tr><th>method</th><th>mean SSIM<br>frame / object</th><th>min SSIM<br>frame / "
         "object</th><th>s below preview<br>frame / object</th><th>frames to recover<br>frame / "
         "object</th><th>mean ms</th></tr>\n";
    for (const Method& m : t.methods) {
      if (m.family == "vtk-full") continue;
      if (m.failed) {
        h += "<tr>" + td(m.label) +
             "<td colspan=\"5\" class=\"failed\">failed: " + xml_escape(m.failure) + "</td></tr>\n";
        continue;
      }
      const Stability& s = m.stability;
      const Stability& o = m.stability_object;
      const auto recover = [](int f) {
        return f < 0 ? std::string("not within the trace") : std::to_string(f);
      };
      h += "<tr>" + td(m.label) +
           td(fmt(m.mean_ssim, 4) + " / " + fmt(m.mean_ssim_object, 4), true) +
           td(fmt(s.min_ssim, 4) + " / " + fmt(o.min_ssim, 4), true) +
           td(fmt(s.seconds_below_preview, 2) + " / " + fmt(o.seconds_below_preview, 2), true) +
           td(recover(s.frames_to_recover) + " / " + recover(o.frames_to_recover), true) +
           td(fmt(m.mean_ms, 2), true) + "</tr>\n";
    }
    h += "</table>\n";
    for (const Method& m : t.methods)
      if (!m.failed) h += triplet(dir, m);
  }
  return h;
}

std::string cameras_section(const Report& r) {
  std::string h = "<h2 id=\"cameras\">What the scene needs</h2>\n";
  h += "<p class=\"note\">The light field alone (every page rendered and resident) on the main "
       "trace, for each camera count: its size (EMPTY pages, all alpha zero, are not stored) and "
       "build time through VTK on this machine, and the SSIM it buys.</p>\n";
  h += "<table><tr><th>cameras</th><th>pages</th><th>stored</th><th>EMPTY (elided)</th><th>MiB "
       "(pages + "
       "fallback)</th><th>build s</th><th>mean SSIM</th><th>mean object SSIM</th><th>min SSIM</th>"
       "<th>median ms</th></tr>\n";
  ChartSeries ssim_s, obj_s, mib_s;
  ssim_s.name = "mean SSIM";
  obj_s.name = "mean object SSIM";
  ssim_s.style = obj_s.style = mib_s.style = SeriesStyle::LineAndPoints;
  mib_s.name = "MiB stored";
  double best = 0, best_object = 0;
  for (const CameraPoint& p : r.sweep)
    if (!p.failed)
      best = std::max(best, p.mean_ssim), best_object = std::max(best_object, p.mean_ssim_object);
  std::string fewest, fewest_object;
  for (const CameraPoint& p : r.sweep) {
    if (p.failed) {
      h += "<tr>" + td(std::to_string(p.cameras), true) +
           "<td colspan=\"9\" class=\"failed\">failed: " + xml_escape(p.failure) + "</td></tr>\n";
      continue;
    }
    const double mib = double(p.bytes) / (1 << 20);
    h += "<tr>" + td(std::to_string(p.cameras), true) + td(std::to_string(p.pages), true) +
         td(std::to_string(p.stored), true) + td(std::to_string(p.empty), true) +
         td(fmt(mib, 2), true) + td(fmt(p.build_s, 2), true) + td(fmt(p.mean_ssim, 4), true) +
         td(fmt(p.mean_ssim_object, 4), true) + td(fmt(p.min_ssim, 4), true) +
         td(fmt(p.median_ms, 2), true) + "</tr>\n";
    ssim_s.x.push_back(p.cameras), ssim_s.y.push_back(p.mean_ssim);
    obj_s.x.push_back(p.cameras), obj_s.y.push_back(p.mean_ssim_object);
    mib_s.x.push_back(p.cameras), mib_s.y.push_back(mib);
    if (fewest.empty() && p.mean_ssim >= best - 0.005)
      fewest = std::to_string(p.cameras) + " cameras (" + fmt(mib, 1) + " MiB) reach mean SSIM " +
               fmt(p.mean_ssim, 4) + ", within 0.005 of the best measured (" + fmt(best, 4) + ")";
    if (fewest_object.empty() && p.mean_ssim_object >= best_object - 0.01)
      fewest_object = std::to_string(p.cameras) + " cameras (" + fmt(mib, 1) +
                      " MiB) reach mean object SSIM " + fmt(p.mean_ssim_object, 4) +
                      ", within 0.01 of the best (" + fmt(best_object, 4) + ")";
  }
  h += "</table>\n";
  if (!fewest.empty())
    h += "<p><b>" + xml_escape(fewest) + "; " + xml_escape(fewest_object) +
         ".</b> (Only the camera counts measured here; the object SSIM is the stricter "
         "measure.)</p>\n";
  Chart c;
  c.title = "SSIM against camera count";
  c.x_label = "cameras";
  c.y_label = "SSIM vs full resolution";
  c.log_x = true;
  c.width = 620;
  c.height = 340;
  c.series = {ssim_s, obj_s};
  Chart m;
  m.title = "Light-field size against camera count";
  m.x_label = "cameras";
  m.y_label = "MiB";
  m.log_x = true;
  m.width = 620;
  m.height = 340;
  m.legend = false;
  mib_s.color = "#9467bd";
  m.series = {mib_s};
  return h + "<div class=\"flex\">" + lfc::io::chart_svg(c) + lfc::io::chart_svg(m) + "</div>\n";
}

std::string key_figures(const Report& r) {
  if (r.traces.empty() || r.traces.front().failed) return "";
  const TraceResult& t = r.traces.front();
  const Method* def = find(t, r.default_method);
  const Method* full = find(t, "vtk-full");
  std::string h = "<p>";
  if (def) {
    h += "On the main trace, " + xml_escape(def->label) + " reaches mean SSIM " +
         fmt(def->mean_ssim, 4) + " (min " + fmt(def->min_ssim, 4) + ") at a mean frame time of " +
         fmt(def->mean_ms, 2) + " ms (median " + fmt(def->median_ms, 2) + " ms)";
    if (full) h += " against " + fmt(full->mean_ms, 1) + " ms for VTK full resolution";
    h += ". ";
  }
  for (const Method& m : t.methods)
    if (m.family == "vtk-preview" && !m.failed)
      h += xml_escape(m.label) + ": " + fmt(m.mean_ssim, 4) + " at " + fmt(m.mean_ms, 2) + " ms. ";
  return h + "</p>\n";
}

}  // namespace

void write_report_page(const Report& r, const std::string& dir) {
  std::string b = "<h1>" + xml_escape(r.title) + "</h1>\n";
  b += "<p class=\"note\">" + xml_escape(r.date) + " &middot; commit " + xml_escape(r.commit) +
       " &middot; made in " + fmt(r.run_seconds, 0) + " s</p>\n";
  b += key_figures(r);
  b += "<p><a href=\"#run\">Run</a> &middot; <a href=\"#stack\">Stack</a> &middot; <a "
       "href=\"#speed\">Speed "
       "against accuracy</a> &middot; <a href=\"#time\">SSIM over time</a> &middot; <a "
       "href=\"#stability\">Stability</a> &middot; <a href=\"#cameras\">What the scene "
       "needs</a></p>\n";
  b += "<h2 id=\"run\">Run</h2>\n<div class=\"flex\"><div><h3>Machine</h3>" + kv_table(r.machine);
  b += "<h3>Command</h3><p><code>" + xml_escape(r.command_line) + "</code></p>";
  b += "<p>SSIM: " + xml_escape(r.ssim_variant) + "</p></div><div><h3>Settings</h3>" +
       kv_table(r.settings) + "</div></div>\n";
  b += stack_section(r);
  if (!r.traces.empty()) b += pareto_section(r, r.traces.front());
  b += "<h2 id=\"time\">SSIM over time</h2>\n";
  for (const TraceResult& t : r.traces)
    if (t.main) {
      b +=
          "<p class=\"note\">Main trace: " + xml_escape(t.description) +
          ". Grey bands: rests, where the LFCVR loop's idle time renders the full frame and pages. "
          "The failure traces' curves are in the stability section.</p>\n";
      b += over_time_charts(r, t);
    }
  b += stability_section(r, dir);
  b += cameras_section(r);
  b += "<h2>Files</h2><p class=\"note\">Beside this page: frames.csv (every frame of every method: "
       "time, "
       "SSIM, object SSIM, sources, idle pages), summary.json (every figure of this page), images/ "
       "(the worst frames).</p>\n";
  lfc::write_text_file(dir + "/report.html", lfc::io::html_document(r.title, b));
}

}  // namespace lfcvr::report
