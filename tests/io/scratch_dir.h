// Test helper: one scratch folder per test process under the system temp folder, removed
// with everything in it when the process exits, so test runs leave nothing behind.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace lfc::io::testing {

/// <tmp>/<prefix>_<pid>, created on first use and removed at exit.
inline std::filesystem::path scratch_dir(const std::string& prefix) {
  struct Owner {
    std::filesystem::path path;
    ~Owner() {
      std::error_code ec;
      if (!path.empty()) std::filesystem::remove_all(path, ec);
    }
  };
  static Owner owner{std::filesystem::temp_directory_path() /
                     (prefix + "_" + std::to_string(::getpid()))};
  std::filesystem::create_directories(owner.path);
  return owner.path;
}

}  // namespace lfc::io::testing
