// Views a light field cannot serve, or serves badly, found from the geometry before any
// frame is rendered (issue 14, item 5: each of these used to render without a word). One
// function shared by every command, the benchmarks and the engine, so that they refuse and
// warn alike. Errors are views whose frames would be wrong whatever is resident (all
// black, or a haze slower than the full aperture); warnings are views that render but with
// a known artefact. The thresholds and the measurements behind them are in the
// lightfield README ("Views it cannot serve").
#pragma once

#include <string>
#include <vector>

namespace lfc {

class LightField;
struct ViewParams;

struct ViewProblem {
  enum class Severity { Warning, Error };
  Severity severity = Severity::Error;
  /// Short stable key for tests and logs: "view-not-finite", "no-camera-spacing",
  /// "aperture-negative", "aperture-above-full", "focus-behind-eye", "focus-before-cameras",
  /// "focus-near-cameras", "focus-magnifies", "few-cameras", "eye-inside-cameras",
  /// "eye-before-camera-plane", "no-light-field-rays".
  std::string kind;
  /// One sentence for the user: what is wrong, what it does to the frame, what to change.
  std::string message;

  bool error() const { return severity == Severity::Error; }
};

/// Every problem of serving `view` from `lf` (empty: none). Pure geometry: camera layout,
/// sphere or plane U, focal plane and aperture; no texels are read.
std::vector<ViewProblem> check_view_servable(const LightField& lf, const ViewParams& view);

/// Throws lfc::Error("context: message") for the first error among `problems`; returns
/// the warnings (for the caller to print or log).
std::vector<ViewProblem> require_servable(const std::vector<ViewProblem>& problems,
                                          const std::string& context);

}  // namespace lfc
