// GoogleTest environment for rendering tests. VTK here renders through X only, so when
// DISPLAY is unset the environment starts a private Xvfb (`-displayfd` lets the server
// pick a free display number, so parallel test processes never race for one), waits until
// it accepts connections, sets DISPLAY, and stops the server when the tests end. The
// server also dies with the test process (PR_SET_PDEATHSIG), so a crash leaks nothing.
// Linking tests/support/xvfb_environment.cpp into a test executable registers it.
#pragma once

#include <sys/types.h>
#include <string>

#include <gtest/gtest.h>

namespace lfc::testing {

class XvfbEnvironment : public ::testing::Environment {
 public:
  void SetUp() override;
  void TearDown() override;

  /// The display the tests render on (":N"), empty before SetUp.
  const std::string& display() const { return display_; }
  /// True when this environment started the server (DISPLAY was unset).
  bool started_server() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
  std::string display_;
};

}  // namespace lfc::testing
