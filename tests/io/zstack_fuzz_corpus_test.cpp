// The reader against the hostile-file corpus of datasets-scripts/make_fuzz_corpus.py
// (mutations of small valid stacks of every flavour, plus what the libFuzzer target found):
// each file, read in a child process, must end within 2 s having grown by less than
// 200 MB, and give either a one-line lfc::Error naming the file or voxels byte-equal to
// tifffile's reading recorded in the manifest (where tifffile reads it). The default memory
// limit is used, so what stops a huge declared size is the file bound, not the limit.
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"

namespace lfc::io {
namespace {

namespace fs = std::filesystem;

const std::string kCorpus = std::string(LFC_SOURCE_DIR) + "/tests/io/fixtures/fuzz";
constexpr double kSecondsPerFile = 2.0;
constexpr long kMaxGrowthKb = 200 * 1024;

std::uint64_t fnv1a(const void* data, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

nlohmann::json manifest() {
  std::ifstream in(kCorpus + "/manifest.json");
  if (!in) return nlohmann::json::object();
  return nlohmann::json::parse(in);
}

long max_rss_kb() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// What the child found: "error <message>" or "volume nz ny nx dtype fnv", then "rss <kb>".
std::string read_in_child(const std::string& path) {
  const long rss0 = max_rss_kb();
  std::string out;
  try {
    const VolumePtr v = read_stack(path);
    char buf[200];
    std::snprintf(buf, sizeof buf, "volume %lld %lld %lld %s %016llx",
                  static_cast<long long>(v->grid().nz), static_cast<long long>(v->grid().ny),
                  static_cast<long long>(v->grid().nx), to_string(v->type()),
                  static_cast<unsigned long long>(fnv1a(v->data(), v->bytes())));
    out = buf;
  } catch (const Error& e) {
    out = std::string("error ") + e.what();
  } catch (const std::exception& e) {
    out = std::string("exception ") + e.what();
  }
  return out + "\nrss " + std::to_string(max_rss_kb() - rss0);
}

struct ChildResult {
  bool finished = false;
  double seconds = 0.0;
  std::string text;  // what the child wrote
  int status = 0;
};

ChildResult run_child(const std::string& path) {
  ChildResult r;
  int fds[2];
  if (::pipe(fds) != 0) return r;
  std::fflush(stdout);
  std::fflush(stderr);
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    const std::string s = read_in_child(path);
    const ssize_t n = ::write(fds[1], s.data(), s.size());
    ::_exit(n == ssize_t(s.size()) ? 0 : 3);
  }
  ::close(fds[1]);
  char buf[4096];
  while (true) {
    const double left =
        kSecondsPerFile * 5 -
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    pollfd p{fds[0], POLLIN, 0};
    if (left <= 0 || ::poll(&p, 1, int(left * 1000) + 1) <= 0) break;
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n <= 0) {
      r.finished = true;
      break;
    }
    r.text.append(buf, std::size_t(n));
  }
  if (!r.finished) ::kill(pid, SIGKILL);
  ::close(fds[0]);
  ::waitpid(pid, &r.status, 0);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::vector<std::string> corpus_paths() {
  std::vector<std::string> out;
  const auto m = manifest();
  if (m.contains("files"))
    for (const auto& e : m["files"]) out.push_back(e["path"].get<std::string>());
  if (out.empty()) out.push_back("(manifest missing)");
  return out;
}

struct Tally {
  std::int64_t errors = 0, equal = 0, unchecked = 0;
  double slowest = 0.0;
  long most_kb = 0;
};

// One corpus file; ASSERTs end this file's check only.
void check_file(const nlohmann::json& e, Tally& t) {
  const std::string rel = e["path"].get<std::string>();
  const std::string path = kCorpus + "/" + rel;
  SCOPED_TRACE(rel);
  const ChildResult r = run_child(path);
  ASSERT_TRUE(r.finished) << "no answer within " << kSecondsPerFile * 5 << " s";
  ASSERT_TRUE(WIFEXITED(r.status) && WEXITSTATUS(r.status) == 0)
      << "the reader crashed (status " << r.status << ")";
  t.slowest = std::max(t.slowest, r.seconds);
  EXPECT_LT(r.seconds, kSecondsPerFile);
  const auto nl = r.text.rfind("\nrss ");
  ASSERT_NE(nl, std::string::npos) << r.text;
  const long kb = std::stol(r.text.substr(nl + 5));
  t.most_kb = std::max(t.most_kb, kb);
  EXPECT_LT(kb, kMaxGrowthKb) << "peak memory grew by " << kb / 1024 << " MiB";
  const std::string answer = r.text.substr(0, nl);
  if (answer.rfind("error ", 0) == 0) {
    const std::string msg = answer.substr(6);
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;  // names the file
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_GT(msg.size(), path.size() + 8) << "says what is wrong";
    ++t.errors;
    return;
  }
  ASSERT_EQ(answer.rfind("volume ", 0), 0u) << answer;
  const nlohmann::json& ref = e["reference"];
  if (ref.is_null()) {
    ++t.unchecked;
    std::printf("[corpus] %s: read, tifffile refuses it: %s\n", rel.c_str(), answer.c_str());
    return;
  }
  char want[200];
  std::snprintf(want, sizeof want, "volume %lld %lld %lld %s %s",
                static_cast<long long>(ref["shape_zyx"][0].get<std::int64_t>()),
                static_cast<long long>(ref["shape_zyx"][1].get<std::int64_t>()),
                static_cast<long long>(ref["shape_zyx"][2].get<std::int64_t>()),
                ref["dtype"].get<std::string>().c_str(), ref["fnv1a"].get<std::string>().c_str());
  EXPECT_EQ(answer, want) << "voxels differ from tifffile's";
  ++t.equal;
}

TEST(ZStackFuzzCorpus, EveryFileEndsQuicklyWithAnErrorOrTifffilesVoxels) {
  const auto m = manifest();
  ASSERT_TRUE(m.contains("files")) << kCorpus << "/manifest.json missing";
  Tally t;
  for (const auto& e : m["files"]) check_file(e, t);
  std::printf("[corpus] %zu files: %lld errors, %lld equal to tifffile, %lld tifffile refuses; "
              "slowest %.3f s, most memory growth %ld KiB\n",
              m["files"].size(), static_cast<long long>(t.errors),
              static_cast<long long>(t.equal), static_cast<long long>(t.unchecked), t.slowest,
              t.most_kb);
}

TEST(ZStackFuzzCorpus, ManifestListsEveryFile) {
  if (!fs::exists(kCorpus)) GTEST_SKIP() << "no corpus";
  std::set<std::string> listed;
  for (const auto& p : corpus_paths()) listed.insert(p);
  for (const auto& it : fs::recursive_directory_iterator(kCorpus)) {
    if (!it.is_regular_file() || it.path().filename() == "manifest.json") continue;
    EXPECT_TRUE(listed.count(fs::relative(it.path(), kCorpus).string())) << it.path();
  }
}

}  // namespace
}  // namespace lfc::io
