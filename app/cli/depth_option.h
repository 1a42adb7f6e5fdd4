// `--depth`, `--depth-factor` and `--depth-estimate` for the commands that can compare
// depth-aware light-field sampling with the focal plane (README "Depth-aware sampling").
#pragma once

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "vtklfc/core/lightfield/depth_render.h"

namespace lfcvr::vtkcli {

struct DepthArgs {
  bool on = false;
  std::uint32_t factor = 4;
  std::string estimate = "half-opacity";

  lfc::DepthRenderOptions options(int threads = 0) const {
    lfc::DepthRenderOptions o;
    o.factor = factor;
    o.estimate = estimate == "half-opacity" ? lfc::DepthEstimate::HalfOpacity
                                            : lfc::DepthEstimate::MeanDepth;
    o.threads = threads;
    return o;
  }
};

inline void add_depth_options(CLI::App* cmd, DepthArgs& a, const char* what) {
  cmd->add_flag("--depth", a.on, what);
  cmd->add_option("--depth-factor", a.factor,
                  "full-resolution texels per depth-layer texel, per axis")
      ->check(CLI::Range(1u, 64u))
      ->capture_default_str();
  cmd->add_option("--depth-estimate", a.estimate,
                  "a texel's depth: mean (opacity-weighted mean depth) or half-opacity (where "
                  "half the ray's opacity has accumulated)")
      ->check(CLI::IsMember({"mean", "half-opacity"}))
      ->capture_default_str();
}

}  // namespace lfcvr::vtkcli
