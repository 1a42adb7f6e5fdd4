// The depth-layer options of the commands that render light fields (README "Depth-aware
// sampling"): `--depth-factor N` and `--depth-estimate`, and for the measuring commands
// that compare with the focal plane, `--depth`; `--slabs N`.
#pragma once

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "vtklfc/core/lightfield/depth_render.h"
#include "vtklfc/core/lightfield/depth_slab.h"

namespace lfcvr::vtkcli {

/// `--depth-factor N`: depth layers at 1/N resolution; `min_factor` 0 lets 0 mean "none".
inline void add_depth_factor_option(CLI::App* cmd, std::uint32_t& factor, const std::string& what,
                                    std::uint32_t min_factor) {
  cmd->add_option("--depth-factor", factor, what)
      ->check(CLI::Range(min_factor, 64u))
      ->capture_default_str();
}

/// `--depth-estimate half-opacity|mean` (lfc::parse_depth_estimate's names).
inline void add_depth_estimate_option(CLI::App* cmd, std::string& estimate) {
  cmd->add_option("--depth-estimate", estimate,
                  "a depth texel: half-opacity (where half the ray's opacity has accumulated) "
                  "or mean (opacity-weighted mean depth)")
      ->check(CLI::IsMember({"mean", "half-opacity"}))
      ->capture_default_str();
}

/// `--no-depth-quartiles`: depth layers without their quartile planes (lfc::DepthField).
inline void add_no_depth_quartiles_flag(CLI::App* cmd, bool& no_quartiles) {
  cmd->add_flag("--no-depth-quartiles", no_quartiles,
                "depth layers without their quartile planes (the sample spread at aperture 0, "
                "where the compositor blends in the preview)");
}

/// `--slabs N`: depth slabs per camera (lfc::LightFieldSpec::slabs, 1 to kMaxDepthSlabs).
inline CLI::Option* add_slabs_option(CLI::App* cmd, std::uint32_t& slabs, const std::string& what) {
  return cmd->add_option("--slabs", slabs, what)
      ->check(CLI::Range(1u, lfc::kMaxDepthSlabs))
      ->capture_default_str();
}

/// `--max-slabs N`: a fit (lfc::scene::FitOptions::max_slabs) also doubles the slab count,
/// from --slabs up to N.
inline CLI::Option* add_max_slabs_option(CLI::App* cmd, std::uint32_t& max_slabs,
                                         const std::string& what) {
  return cmd->add_option("--max-slabs", max_slabs, what)
      ->check(CLI::Range(1u, lfc::kMaxDepthSlabs));
}

struct DepthArgs {
  bool on = false;
  std::uint32_t factor = 4;
  std::string estimate = "half-opacity";

  lfc::DepthRenderOptions options(int threads = 0) const {
    lfc::DepthRenderOptions o;
    o.factor = factor;
    o.estimate = lfc::parse_depth_estimate(estimate);
    o.threads = threads;
    return o;
  }
};

/// The layers' resolution and estimate; with `flag_what`, also `--depth` (measurements that
/// render depth-aware beside the focal plane only when asked).
inline void add_depth_options(CLI::App* cmd, DepthArgs& a, const char* flag_what = nullptr) {
  if (flag_what) cmd->add_flag("--depth", a.on, flag_what);
  add_depth_factor_option(cmd, a.factor, "full-resolution texels per depth-layer texel, per axis",
                          1u);
  add_depth_estimate_option(cmd, a.estimate);
}

}  // namespace lfcvr::vtkcli
