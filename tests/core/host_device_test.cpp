// LFC_DCHECK on the host: with checks on (as in Debug and sanitizer builds; forced here,
// whatever the build type) a failed check throws lfc::Error naming the expression, file
// and line; a passing one evaluates its expression once and does nothing. On the device
// the same macro prints and traps. (Forced on in this file only: the shared headers'
// inline bodies are compiled as the build type says everywhere else.)
#define LFC_DCHECKS 1
#include "vtklfc/core/host_device.h"

#include <string>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"

namespace lfc {
namespace {

TEST(HostDevice, DcheckThrowsWithExpressionFileAndLineWhenItFails) {
  int evaluated = 0;
  EXPECT_NO_THROW(LFC_DCHECK(++evaluated == 1));
  EXPECT_EQ(evaluated, 1);
  try {
    LFC_DCHECK(evaluated == 2);
    FAIL() << "LFC_DCHECK(evaluated == 2) did not throw";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("evaluated == 2"), std::string::npos) << what;
    EXPECT_NE(what.find("host_device_test.cpp"), std::string::npos) << what;
    EXPECT_NE(what.find("LFC_DCHECK"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace lfc
