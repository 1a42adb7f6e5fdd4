// `lfcvr report`: the arguments, the staged output folder and the measuring run
// (cmd_vtk_report_run.cpp: every method on every trace, and the camera sweep) that the
// command (cmd_vtk_report.cpp) drives. Shared by those two files only.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "app/cli/interrupt.h"
#include "app/cli/report_model.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/trace/trace.h"
#include "vtklfc/io/csv.h"
#include "vtklfc/vtk/stack_scene.h"

namespace lfcvr::report {

struct ReportArgs {
  vtkcli::StackArgs stack;
  std::vector<std::string> traces;
  std::vector<std::string> compare;
  std::string size = "640x360";
  std::uint32_t cameras = 256;
  std::uint32_t slabs = 1;  ///< depth slabs per camera of every light field of the report
  std::vector<std::uint32_t> camera_sweep{16, 32, 64, 128};
  std::uint32_t few_cameras = 16;
  int frames = 60;
  int failure_frames = 50;
  double fps = 25.0;
  std::vector<std::string> failures{"jumps",   "reversal", "fast-spin",
                                    "zoom-in", "poles",    "focus-far"};
  std::vector<double> lods{2.0, 4.0};
  std::vector<std::string> strategies{"on-demand", "lru", "perspective-dr", "probability"};
  std::string idle = "32pages";
  std::vector<std::string> idle_sweep{"8pages", "128pages"};
  std::string budget = "64pages";
  std::string cache_size = "256MB";
  std::string backend = "auto";
  std::string mapper = "gpu";
  int threads = 0;
  bool save_frames = false;
  std::string out;
};

inline std::string fmt_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// A trace of the report, with what it is for.
struct TraceJob {
  lfc::Trace trace;
  std::string name, description, source;
  bool main = false;
};

/// The failure trace of this name (jumps, reversal, fast-spin, zoom-in, poles, focus-far).
TraceJob failure_trace(const std::string& name, int frames, double fps);

/// The report is written into a temporary sibling of --out and renamed over it at the end;
/// destroyed before commit() (an error, Ctrl-C), the temporary folder is removed.
class StagedFolder {
 public:
  explicit StagedFolder(const std::string& out)
      : out_(std::filesystem::absolute(out).lexically_normal()) {
    if (out_.filename().empty()) out_ = out_.parent_path();
    std::error_code ec;
    if (!std::filesystem::is_directory(out_.parent_path(), ec))
      throw lfc::Error(out + ": the folder '" + out_.parent_path().string() + "' does not exist");
    if (std::filesystem::exists(out_, ec)) {
      if (!std::filesystem::is_directory(out_, ec))
        throw lfc::Error(out + ": exists and is not a folder");
      const bool empty = std::filesystem::is_empty(out_, ec);
      if (!empty && !std::filesystem::exists(out_ / "report.html") &&
          !std::filesystem::exists(out_ / "summary.json"))
        throw lfc::Error(out + ": exists and holds no earlier report; refusing to replace it");
    }
    temp_ = out_.parent_path() / (out_.filename().string() + ".tmp-" + std::to_string(::getpid()));
    std::filesystem::remove_all(temp_, ec);
    std::filesystem::create_directories(temp_ / "images", ec);
    if (ec) throw lfc::Error(temp_.string() + ": cannot create the folder: " + ec.message());
  }
  ~StagedFolder() {
    std::error_code ec;
    if (!committed_) std::filesystem::remove_all(temp_, ec);
  }
  std::string path(const std::string& rel = "") const { return (temp_ / rel).string(); }
  void commit() {
    std::error_code ec;
    const std::filesystem::path old =
        out_.parent_path() / (out_.filename().string() + ".old-" + std::to_string(::getpid()));
    if (std::filesystem::exists(out_, ec)) std::filesystem::rename(out_, old, ec);
    if (ec)
      throw lfc::Error(out_.string() + ": cannot move the earlier report aside: " + ec.message());
    std::filesystem::rename(temp_, out_, ec);
    if (ec)
      throw lfc::Error(out_.string() +
                       ": cannot rename the new report into place: " + ec.message());
    committed_ = true;
    std::filesystem::remove_all(old, ec);
  }

 private:
  std::filesystem::path out_, temp_;
  bool committed_ = false;
};

/// Progress lines on stderr, one per measured step; the place Ctrl-C is noticed between steps.
struct Progress {
  vtkcli::Clock::time_point start = vtkcli::Clock::now();
  std::size_t done = 0, total = 0;
  bool quiet = false;
  void begin(const std::string& what) {
    if (g_interrupted) throw lfc::Cancelled();
    if (!quiet)
      std::fprintf(stderr, "report [%zu/%zu, %.0f s]: %s\n", done + 1, total, vtkcli::since(start),
                   what.c_str());
  }
  void end() { ++done; }
};

/// What the command needs of the run beside the report's traces and sweep.
struct RunFacts {
  std::string vtk_description, backend_description;
  std::uint32_t page_size = 0, page_count = 0;
};

/// Measures every method on every trace (rep.traces) and the camera sweep (rep.sweep);
/// frames go into `csv`, worst-frame images (and with --save-frames every frame) under `out`.
RunFacts measure(ReportArgs& a, const std::vector<TraceJob>& jobs,
                 const std::shared_ptr<lfc::scene::VolumeScene>& scene, StagedFolder& out,
                 lfc::io::CsvTable& csv, Report& rep);

}  // namespace lfcvr::report
