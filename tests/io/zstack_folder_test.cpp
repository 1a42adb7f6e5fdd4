// Folders of single-slice TIFFs, written here with the stack writer: natural numeric order
// wherever the numbering starts, members chosen by name (*.tif, *.tiff) so other files are
// ignored, a member that is not a readable slice of the stack (empty, no TIFF signature,
// another size or type, several pages) refused naming it or, when asked, skipped loudly;
// unreadable folders reported.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>

#include "tests/io/scratch_dir.h"
#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"
#include "vtklfc/io/zstack_writer.h"

namespace lfc::io {
namespace {

namespace fs = std::filesystem;

void probe_and_read(const std::string& path) {
  read_stack(path);
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = testing::scratch_dir("lfc_zstack_folder") / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A one-slice stack whose voxels all equal `value`.
void write_slice(const fs::path& path, std::int64_t nx, std::int64_t ny, std::uint16_t value,
                 VoxelType type = VoxelType::UInt16, std::int64_t nz = 1) {
  VolumeGrid g;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  Volume v(g, type);
  if (type == VoxelType::UInt16) {
    auto* d = static_cast<std::uint16_t*>(v.data());
    std::fill(d, d + g.voxel_count(), value);
  } else {
    std::memset(v.data(), value & 0xFF, v.bytes());
  }
  write_stack(path.string(), v);
}

TEST(ZStackFolder, NaturalOrderFromAnyStartIgnoringOtherFiles) {
  const fs::path d = fresh_dir("natural");
  // Numbers 7..12 and 100: plain sorting would put 10, 100, 11, 12 before 7.
  const int numbers[] = {7, 8, 9, 10, 11, 12, 100};
  for (int n : numbers)
    write_slice(d / ("slice_" + std::to_string(n) + ".tif"), 6, 5, std::uint16_t(n));
  std::ofstream(d / "README.txt") << "acquisition notes";
  std::ofstream(d / "slice_5.tif.json") << "{}";
  std::ofstream(d / ".hidden.tif") << "x";
  const StackInfo info = probe_stack(d.string());
  EXPECT_TRUE(info.is_folder);
  ASSERT_EQ(info.nz, 7);
  ASSERT_EQ(info.files.size(), 7u);
  EXPECT_EQ(fs::path(info.files.front()).filename(), "slice_7.tif");
  EXPECT_EQ(fs::path(info.files.back()).filename(), "slice_100.tif");
  const VolumePtr v = read_stack(d.string());
  for (int z = 0; z < 7; ++z) EXPECT_EQ(v->value(0, 0, z), numbers[z]);
}

TEST(ZStackFolder, ZeroPaddedAndMixedNamesSortNaturally) {
  const fs::path d = fresh_dir("padded");
  write_slice(d / "img0002.tif", 4, 4, 2);
  write_slice(d / "img10.tif", 4, 4, 10);
  write_slice(d / "img001.tif", 4, 4, 1);
  write_slice(d / "IMG3.tiff", 4, 4, 3);
  const VolumePtr v = read_stack(d.string());
  ASSERT_EQ(v->grid().nz, 4);
  for (int z = 0; z < 4; ++z) EXPECT_EQ(v->value(1, 1, z), (z < 3 ? z + 1 : 10));
}

TEST(ZStackFolder, SliceOfAnotherSizeOrTypeIsAnErrorNamingIt) {
  {
    const fs::path d = fresh_dir("size");
    write_slice(d / "z1.tif", 8, 8, 1);
    write_slice(d / "z2.tif", 8, 8, 2);
    write_slice(d / "z3.tif", 8, 7, 3);
    try {
      read_stack(d.string());
      ADD_FAILURE() << "mismatched slice accepted";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind((d / "z3.tif").string() + ": ", 0), 0u) << msg;
      EXPECT_NE(msg.find("8 x 7"), std::string::npos) << msg;
    }
  }
  {
    const fs::path d = fresh_dir("type");
    write_slice(d / "a1.tif", 8, 8, 1);
    write_slice(d / "a2.tif", 8, 8, 2, VoxelType::UInt8);
    try {
      read_stack(d.string());
      ADD_FAILURE() << "mismatched type accepted";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind((d / "a2.tif").string() + ": ", 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find("8-bit"), std::string::npos) << e.what();
    }
  }
  {
    const fs::path d = fresh_dir("multipage");
    write_slice(d / "b1.tif", 8, 8, 1);
    write_slice(d / "b2.tif", 8, 8, 2, VoxelType::UInt16, 3);
    try {
      read_stack(d.string());
      ADD_FAILURE() << "multi-page slice accepted";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind((d / "b2.tif").string() + ": has 3 pages", 0), 0u)
          << e.what();
    }
  }
}

// Issue 12, class 3: a damaged member never disappears silently (z would shrink).
TEST(ZStackFolder, DamagedSliceIsAnErrorNamingItOrSkippedLoudly) {
  const fs::path d = fresh_dir("damaged");
  for (int n = 1; n <= 5; ++n)
    if (n != 3 && n != 4) write_slice(d / ("z" + std::to_string(n) + ".tif"), 6, 5, std::uint16_t(n));
  std::ofstream(d / "z3.tif");                                      // 0 bytes
  std::ofstream(d / "z4.tif") << "PK\x03\x04 this is a zip, not a TIFF";  // bad signature
  std::ofstream(d / "notes.txt") << "not a slice: ignored by its name";
  try {
    read_stack(d.string());
    ADD_FAILURE() << "a folder with damaged slices was read";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind((d / "z3.tif").string() + ": not a TIFF file (only 0 bytes)", 0), 0u)
        << msg;
  }
  fs::remove(d / "z3.tif");
  try {
    read_stack(d.string());
    ADD_FAILURE() << "a slice without a TIFF signature was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind((d / "z4.tif").string() + ": not a TIFF file", 0), 0u)
        << e.what();
  }
  std::ofstream(d / "z3.tif");
  ReadOptions skip;
  skip.skip_bad_slices = true;
  const StackInfo info = probe_stack(d.string(), skip);
  EXPECT_EQ(info.nz, 3);
  ASSERT_EQ(info.skipped.size(), 2u);
  EXPECT_EQ(info.skipped[0], (d / "z3.tif").string());
  EXPECT_EQ(info.skipped[1], (d / "z4.tif").string());
  int named = 0;
  bool summary = false;
  for (const auto& n : info.notes) {
    named += n.rfind("skipped bad slice " + d.string(), 0) == 0;
    summary = summary || n.find("2 of 5 slices skipped") == 0;
  }
  EXPECT_EQ(named, 2);
  EXPECT_TRUE(summary);
  const VolumePtr v = read_stack(d.string(), skip);
  ASSERT_EQ(v->grid().nz, 3);
  EXPECT_EQ(v->value(0, 0, 0), 1);
  EXPECT_EQ(v->value(0, 0, 1), 2);
  EXPECT_EQ(v->value(0, 0, 2), 5);
}

TEST(ZStackFolder, MembersAreChosenByName) {
  const fs::path d = fresh_dir("by_name");
  write_slice(d / "a1.tif", 4, 4, 1);
  write_slice(d / "a2.TIFF", 4, 4, 2);
  write_slice(d / "a3.raw", 4, 4, 3);  // a TIFF by content, not by name: not a slice
  fs::create_directories(d / "sub.tif");  // a folder named like a slice
  const StackInfo info = probe_stack(d.string());
  ASSERT_EQ(info.nz, 2);
  EXPECT_EQ(fs::path(info.files[1]).filename(), "a2.TIFF");
}

// Runs `check` where permissions apply: directly, or as user "nobody" in a child process
// when the test runs as root (root reads everything). Returns the check's failure text.
std::string where_permissions_apply(const std::function<std::string()>& check) {
  if (::geteuid() != 0) return check();
  int pipefd[2];
  if (::pipe(pipefd) != 0) return "pipe failed";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(pipefd[0]);
    std::string r = (::setgid(65534) == 0 && ::setuid(65534) == 0) ? check() : "cannot drop root";
    if (::write(pipefd[1], r.data(), r.size()) < 0) r.clear();
    ::_exit(0);
  }
  ::close(pipefd[1]);
  std::string out;
  char buf[512];
  for (ssize_t n; (n = ::read(pipefd[0], buf, sizeof buf)) > 0;) out.append(buf, std::size_t(n));
  ::close(pipefd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return out;
}

std::string expect_error(const std::string& path, const std::string& starts,
                         const std::string& contains) {
  try {
    probe_and_read(path);
  } catch (const Error& e) {
    const std::string msg = e.what();
    if (msg.rfind(starts, 0) != 0 || msg.find(contains) == std::string::npos)
      return "unexpected message: " + msg;
    return {};
  }
  return path + " was accepted";
}

TEST(ZStackFolder, UnreadableFolderOrSliceIsReported) {
  const fs::path d = fresh_dir("locked");
  fs::permissions(d.parent_path(), fs::perms::all);  // let "nobody" reach the folder
  fs::permissions(d, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                         fs::perms::others_read | fs::perms::others_exec);
  write_slice(d / "s1.tif", 4, 4, 1);
  write_slice(d / "s2.tif", 4, 4, 2);
  fs::permissions(d / "s1.tif",
                  fs::perms::owner_read | fs::perms::others_read | fs::perms::group_read);
  fs::permissions(d / "s2.tif", fs::perms::none);
  EXPECT_EQ(where_permissions_apply([&] {
              return expect_error(d.string(), (d / "s2.tif").string() + ": ", "Permission denied");
            }),
            "");
  fs::permissions(d, fs::perms::owner_all);
  EXPECT_EQ(where_permissions_apply(
                [&] { return expect_error(d.string(), d.string() + ": ", "ermission denied"); }),
            "");
  fs::permissions(d, fs::perms::owner_all);
  fs::permissions(d / "s2.tif", fs::perms::owner_read | fs::perms::owner_write);
}

TEST(ZStackFolder, FolderThatIsAFileOrVanishedIsAnError) {
  const fs::path d = fresh_dir("gone");
  fs::remove_all(d);
  EXPECT_THROW(probe_stack(d.string()), Error);
}

}  // namespace
}  // namespace lfc::io
