// `mpirun -np N lfcvr lightfield build` end to end on the golgi stack: the store that two
// ranks write is byte for byte the one-process store (and so is -np 1's), and a rank that
// dies fails the build, leaves no store behind and an existing store untouched. Skips when
// the stack or mpirun is absent.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/cli_run.h"

namespace {

namespace fs = std::filesystem;

const std::string kGolgi =
    std::string(LFC_SHARED_DATA_DIR) + "/stacks/xyz_calibrated_16bit__golgi_bfa.tif";
const std::string kBuild =
    "lightfield build -q --stack " + kGolgi + " --cameras 12 --size 160x160 --mapper cpu --out ";

using lfc::testing::contains;
using lfc::testing::RunResult;

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Root may run OpenMPI only when it says so (CI containers run as root). A job that hangs
// fails its test after 5 minutes instead of stalling the suite.
std::string mpirun(int ranks) {
  std::string env =
      ::geteuid() == 0 ? "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " : "env ";
  return "timeout 300 " + env + LFC_MPIRUN + " -np " + std::to_string(ranks) + " --oversubscribe";
}

class MpiBuild : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
    if (std::string(LFC_MPIRUN).empty() || !fs::exists(LFC_MPIRUN))
      GTEST_SKIP() << "mpirun not found";
    dir_ = fs::temp_directory_path() /
           ("lfcvr_mpi_build_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  std::string out(const std::string& name) const { return (dir_ / name).string(); }
  // One-process build (no mpirun), as today.
  RunResult build_here(const std::string& store) const {
    return lfc::testing::run_lfcvr(kBuild + store);
  }
  RunResult build_on(int ranks, const std::string& store, const std::string& env = "") const {
    return lfc::testing::run_lfcvr(kBuild + store, env + " " + mpirun(ranks));
  }
  void expect_same_store(const std::string& a, const std::string& b) const {
    for (const char* f : {"manifest.json", "pages.bin", "fallback.bin"}) {
      const std::string x = read_bytes(fs::path(a) / f), y = read_bytes(fs::path(b) / f);
      EXPECT_FALSE(x.empty()) << a << "/" << f;
      EXPECT_EQ(x.size(), y.size()) << f;
      EXPECT_TRUE(x == y) << f << " differs between " << a << " and " << b;
    }
  }
  bool any_temporary_store() const {
    for (const auto& e : fs::directory_iterator(dir_))
      if (contains(e.path().filename().string(), ".tmp-")) return true;
    return false;
  }
  fs::path dir_;
};

TEST_F(MpiBuild, TwoRanksWriteTheOneProcessStoreByteForByte) {
  const RunResult one = build_here(out("one"));
  ASSERT_EQ(one.status, 0) << one.output;
  const RunResult two =
      lfc::testing::run_lfcvr("lightfield build --stack " + kGolgi +
                                  " --cameras 12 --size 160x160 --mapper cpu --out " + out("two"),
                              mpirun(2));
  ASSERT_EQ(two.status, 0) << two.output;
  EXPECT_TRUE(contains(two.output, "on 2 ranks (1 node)")) << two.output;
  EXPECT_TRUE(contains(two.output, "rank 1 (")) << two.output;
  EXPECT_TRUE(contains(two.output, "once per node in shared memory")) << two.output;
  expect_same_store(out("one"), out("two"));
  EXPECT_FALSE(any_temporary_store());
}

TEST_F(MpiBuild, OneRankIsTheOneProcessBuild) {
  const RunResult one = build_here(out("one"));
  ASSERT_EQ(one.status, 0) << one.output;
  const RunResult np1 = build_on(1, out("np1"));
  ASSERT_EQ(np1.status, 0) << np1.output;
  expect_same_store(out("one"), out("np1"));
}

TEST_F(MpiBuild, ThreeRanksOnTwoCoresStillAgree) {
  // More ranks than cores and an uneven split (12 cameras of unequal cost over 3 ranks).
  const RunResult one = build_here(out("one"));
  ASSERT_EQ(one.status, 0) << one.output;
  const RunResult three = build_on(3, out("three"));
  ASSERT_EQ(three.status, 0) << three.output;
  expect_same_store(out("one"), out("three"));
}

TEST_F(MpiBuild, ADyingRankFailsTheBuildAndLeavesNoStore) {
  const RunResult dead = build_on(2, out("dead"), "LFCVR_TEST_KILL_RANK=1");
  EXPECT_NE(dead.status, 0) << dead.output;
  EXPECT_FALSE(fs::exists(out("dead"))) << dead.output;
  EXPECT_FALSE(any_temporary_store());
  // mpirun names the rank that died.
  EXPECT_TRUE(contains(dead.output, "rank 1")) << dead.output;
}

TEST_F(MpiBuild, ADyingRankLeavesAnExistingStoreUntouched) {
  const RunResult first = build_here(out("lf"));
  ASSERT_EQ(first.status, 0) << first.output;
  const std::string before = read_bytes(fs::path(out("lf")) / "pages.bin");
  const RunResult dead = lfc::testing::run_lfcvr(
      "lightfield build -q --stack " + kGolgi + " --cameras 12 --size 96x96 --mapper cpu --force" +
          " --out " + out("lf"),
      "LFCVR_TEST_KILL_RANK=1 " + mpirun(2));
  EXPECT_NE(dead.status, 0) << dead.output;
  EXPECT_EQ(read_bytes(fs::path(out("lf")) / "pages.bin"), before);
  EXPECT_FALSE(any_temporary_store());
}

TEST_F(MpiBuild, AnErrorOnOneRankStopsEveryRankWithItsMessage) {
  // Rank 0 refuses the target; the others must not wait for it forever.
  fs::create_directories(out("not_a_store"));
  const RunResult r = build_on(2, out("not_a_store") + " --force");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "rank 0 of 2")) << r.output;
  EXPECT_TRUE(contains(r.output, "is not a light-field store")) << r.output;
}

}  // namespace
