// A light-field build spread over the ranks of an MPI job (`mpirun -np N lfcvr lightfield
// build ...`). Every rank builds the same light field geometry (checked by a fingerprint),
// takes its share of the cameras from split_cameras (balanced by texels), and renders
// them through its own PageRenderer: fallback images first, then each camera's pages
// exactly as the one-process build renders them (a camera's pages as one run), so the
// texels are the same bytes. Ranks other than 0 send each finished camera (its fallback
// image, page states and non-empty pages) to rank 0 as one message, at most a few in
// flight; rank 0 renders its own share and takes the messages between its renders, so
// transfer overlaps rendering, and ends with the complete light field in memory for the
// one writer (write_light_field_store, atomic). A rank that dies takes the job down
// (mpirun stops every rank), so rank 0 never writes a store with missing cameras.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vtklfc/distributed/mpi_session.h"
#include "vtklfc/distributed/work_split.h"
#include "vtklfc/vtk/lightfield_build.h"

namespace lfc::dist {

/// What one rank did, gathered on rank 0.
struct RankReport {
  std::string host;
  std::uint32_t cameras = 0;
  std::uint64_t cost = 0;  ///< estimated texels (camera_cost) of its share
  scene::PageRenderResult pages, fallback;
  double seconds = 0.0;          ///< its rendering and sending, wall time
  std::uint64_t peak_rss = 0;    ///< bytes (VmHWM), shared stack pages included
  std::uint64_t shared_rss = 0;  ///< bytes of it in shared memory (RssShmem)
};

struct DistributedBuild {
  /// Rank 0: the complete light field, page_result/fallback_result summed over the ranks
  /// (seconds: rank 0's wall time until the last camera arrived). Other ranks: geometry only.
  scene::RenderedLightField built;
  WorkSplit split;
  std::vector<RankReport> ranks;  ///< rank 0: one per rank
  double wait_seconds = 0.0;      ///< rank 0: waiting for others after its own share
};

/// Collective over the world. Throws lfc::Error (a rank's light field differs, a malformed
/// message) or lfc::Cancelled (progress returned false); the caller aborts the job then.
/// `progress` is called on every rank; on rank 0 the page counts are the whole job's.
DistributedBuild render_light_field_mpi(MpiSession& mpi, std::shared_ptr<scene::VolumeScene> scene,
                                        LightField lf, scene::MapperKind mapper,
                                        const scene::PageRenderOptions& options = {},
                                        const scene::BuildProgressFn& progress = {});

/// FNV-1a digest of the cameras and page size: equal on every rank or the ranks would
/// build different light fields.
std::uint64_t light_field_fingerprint(const LightField& lf);

/// Test hook: when LFCVR_TEST_KILL_RANK=R is set, rank R kills itself (SIGKILL) after
/// sending its first camera, as a crashed rank would.
void maybe_kill_for_test(const MpiSession& mpi);

}  // namespace lfc::dist
