// `--spacing X,Y,Z` for every command that loads a stack: the voxel spacing in micron that
// replaces the file's (uncalibrated files, wrong metadata). The text is checked by
// lfc::io::parse_spacing, and apply_spacing puts it into lfc::io::ReadOptions, so every
// reader of stacks honours it the same way.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"

namespace lfcvr {

inline CLI::Option* add_spacing_option(CLI::App* cmd, std::string& text) {
  return cmd
      ->add_option("--spacing", text,
                   "voxel spacing X,Y,Z in micron, replacing the file's (e.g. 0.1,0.1,0.4)")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            try {
              lfc::io::parse_spacing(s);
            } catch (const lfc::Error& e) {
              return e.what();
            }
            return {};
          },
          "X,Y,Z"));
}

/// Sets options.spacing from the option's text (empty: the file's spacing).
inline void apply_spacing(const std::string& text, lfc::io::ReadOptions& options) {
  if (!text.empty()) options.spacing = lfc::io::parse_spacing(text);
}

}  // namespace lfcvr
