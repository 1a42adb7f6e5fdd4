// `lfcvr report --compare A B`: two earlier reports side by side (CPU against GPU, two
// commits, two settings), read back from their summary.json. Differences are highlighted:
// settings and facts that differ, methods present in one report only, SSIM changes above
// 0.005 and frame-time ratios beyond 1.2. No command is registered here.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "app/cli/report_model.h"
#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/error.h"
#include "vtklfc/io/html_page.h"
#include "vtklfc/io/svg_chart.h"

namespace lfcvr::report {

namespace {

using lfc::io::xml_escape;

constexpr double kSsimChange = 0.005;
constexpr double kTimeRatio = 1.2;

Report read_report(const std::string& dir) {
  const std::string path = dir + "/summary.json";
  std::ifstream in(path);
  if (!in) throw lfc::Error(path + ": cannot be read (not a report folder?)");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw lfc::Error(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  return report_from_json(j, path);
}

std::string fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string cell(const std::string& text, const char* cls = "") {
  return std::string("<td class=\"num ") + cls + "\">" + xml_escape(text) + "</td>";
}

/// A higher-is-better value of A and B, with B's cell marked better or worse.
std::string ssim_cells(double a, double b) {
  const double d = b - a;
  const char* cls = d > kSsimChange ? "better" : d < -kSsimChange ? "worse" : "";
  return cell(fmt(a, 4)) + cell(fmt(b, 4), cls) + cell((d >= 0 ? "+" : "") + fmt(d, 4), cls);
}
/// A lower-is-better time of A and B.
std::string time_cells(double a, double b) {
  const double ratio = a > 0 ? b / a : 0.0;
  const char* cls = ratio > kTimeRatio                        ? "worse"
                    : (ratio > 0 && ratio < 1.0 / kTimeRatio) ? "better"
                                                              : "";
  return cell(fmt(a, 2)) + cell(fmt(b, 2), cls) + cell(fmt(ratio, 2) + "x", cls);
}

std::string facts_table(const Report& a, const Report& b) {
  std::map<std::string, std::pair<std::string, std::string>> rows;
  const auto add = [&](const std::string& key, const std::string& va, const std::string& vb) {
    rows[key] = {va, vb};
  };
  add("stack", a.stack.path, b.stack.path);
  add("shape", a.stack.shape, b.stack.shape);
  add("commit", a.commit, b.commit);
  add("date", a.date, b.date);
  add("command", a.command_line, b.command_line);
  add("run time, s", fmt(a.run_seconds, 0), fmt(b.run_seconds, 0));
  const auto strings = [](const nlohmann::json& j, const std::string& prefix, auto& out,
                          bool first) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string v = it->is_string() ? it->get<std::string>() : it->dump();
      auto& row = out[prefix + it.key()];
      (first ? row.first : row.second) = v;
    }
  };
  strings(a.machine, "machine: ", rows, true);
  strings(b.machine, "machine: ", rows, false);
  strings(a.settings, "setting: ", rows, true);
  strings(b.settings, "setting: ", rows, false);
  std::string h = "<table><tr><th></th><th>A</th><th>B</th></tr>\n";
  for (const auto& [key, v] : rows) {
    const bool differs = v.first != v.second;
    h += std::string("<tr") + (differs ? " class=\"changed\"" : "") + "><th>" + xml_escape(key) +
         "</th><td>" + xml_escape(v.first.empty() ? "(absent)" : v.first) + "</td><td>" +
         xml_escape(v.second.empty() ? "(absent)" : v.second) + "</td></tr>\n";
  }
  return h + "</table>\n";
}

std::string trace_table(const TraceResult* ta, const TraceResult* tb) {
  std::string h =
      "<table><tr><th>method</th><th>mean SSIM A</th><th>B</th><th>B - A</th>"
      "<th>min SSIM A</th><th>B</th><th>B - A</th><th>mean ms A</th><th>B</th>"
      "<th>B / A</th></tr>\n";
  std::vector<std::string> ids;
  std::set<std::string> seen;
  for (const TraceResult* t : {ta, tb})
    if (t)
      for (const Method& m : t->methods)
        if (seen.insert(m.id).second) ids.push_back(m.id);
  const auto find = [](const TraceResult* t, const std::string& id) -> const Method* {
    if (!t) return nullptr;
    for (const Method& m : t->methods)
      if (m.id == id) return &m;
    return nullptr;
  };
  for (const std::string& id : ids) {
    const Method* a = find(ta, id);
    const Method* b = find(tb, id);
    h += "<tr><td>" + xml_escape(id) + "</td>";
    if (!a || !b || a->failed || b->failed) {
      const auto state = [](const Method* m) {
        return !m          ? std::string("not in this report")
               : m->failed ? "failed: " + m->failure
                           : "measured";
      };
      h += "<td colspan=\"9\" class=\"changed\">A: " + xml_escape(state(a)) +
           "; B: " + xml_escape(state(b)) + "</td></tr>\n";
      continue;
    }
    h += ssim_cells(a->mean_ssim, b->mean_ssim) + ssim_cells(a->min_ssim, b->min_ssim) +
         time_cells(a->mean_ms, b->mean_ms) + "</tr>\n";
  }
  return h + "</table>\n";
}

}  // namespace

void write_compare_page(const std::string& dir_a, const std::string& dir_b,
                        const std::string& out_dir) {
  const Report a = read_report(dir_a);
  const Report b = read_report(dir_b);
  const std::string title = "lfcvr report comparison: A " + a.title + " / B " + b.title;
  std::string h = "<h1>Comparison of two lfcvr reports</h1>\n";
  h += "<p>A: <code>" + xml_escape(dir_a) + "</code> (" + xml_escape(a.title) + ")<br>B: <code>" +
       xml_escape(dir_b) + "</code> (" + xml_escape(b.title) + ")</p>\n";
  h += "<p class=\"note\">Highlighted: settings and facts that differ (yellow); in B, SSIM higher "
       "by more "
       "than " +
       fmt(kSsimChange, 3) + " or a frame time below 1/" + fmt(kTimeRatio, 1) +
       " of A's (green), SSIM lower by more than " + fmt(kSsimChange, 3) +
       " or a frame time above " + fmt(kTimeRatio, 1) +
       "x A's (red); methods measured in one report only (yellow). Frame times of two "
       "machines compare machines, not only methods.</p>\n";
  h += "<h2>Run</h2>\n" + facts_table(a, b);
  std::vector<std::string> names;
  std::set<std::string> seen;
  for (const Report* r : {&a, &b})
    for (const TraceResult& t : r->traces)
      if (seen.insert(t.name).second) names.push_back(t.name);
  const auto find = [](const Report& r, const std::string& name) -> const TraceResult* {
    for (const TraceResult& t : r.traces)
      if (t.name == name) return &t;
    return nullptr;
  };
  for (const std::string& n : names) {
    const TraceResult* ta = find(a, n);
    const TraceResult* tb = find(b, n);
    h += "<h2>Trace " + xml_escape(n) + "</h2>\n";
    if (!ta || !tb)
      h += "<p class=\"changed\">only in report " + std::string(ta ? "A" : "B") + "</p>\n";
    if ((ta && ta->failed) || (tb && tb->failed))
      h += "<p class=\"failed\">A: " + xml_escape(ta ? ta->failure : "") +
           " B: " + xml_escape(tb ? tb->failure : "") + "</p>\n";
    h += trace_table(ta, tb);
  }
  h += "<h2>What the scene needs</h2>\n<table><tr><th>cameras</th><th>mean SSIM "
       "A</th><th>B</th><th>B - A</th>"
       "<th>MiB A</th><th>MiB B</th><th>build s A</th><th>B</th><th>B / A</th></tr>\n";
  std::map<std::uint32_t, std::pair<const CameraPoint*, const CameraPoint*>> cams;
  for (const CameraPoint& p : a.sweep) cams[p.cameras].first = &p;
  for (const CameraPoint& p : b.sweep) cams[p.cameras].second = &p;
  for (const auto& [n, pq] : cams) {
    h += "<tr><td class=\"num\">" + std::to_string(n) + "</td>";
    const CameraPoint* pa = pq.first;
    const CameraPoint* pb = pq.second;
    if (!pa || !pb || pa->failed || pb->failed) {
      h += "<td colspan=\"8\" class=\"changed\">measured in " +
           std::string(pa && !pa->failed ? "A" : "") + (pb && !pb->failed ? " B" : "") +
           " only</td></tr>\n";
      continue;
    }
    h += ssim_cells(pa->mean_ssim, pb->mean_ssim) + cell(fmt(double(pa->bytes) / (1 << 20), 2)) +
         cell(fmt(double(pb->bytes) / (1 << 20), 2)) + time_cells(pa->build_s, pb->build_s) +
         "</tr>\n";
  }
  h += "</table>\n";
  lfc::write_text_file(out_dir + "/report.html", lfc::io::html_document(title, h));
}

}  // namespace lfcvr::report
