// The z-stack read once per node, not once per rank: node rank 0 decodes it slice by
// slice straight into an MPI shared-memory window (MPI_Win_allocate_shared) and the other
// ranks of the node map the same pages, so a node holds one copy of the voxels whatever
// its rank count. Every rank probes the file's metadata itself (cheap), so all agree on
// shape, type and spacing and a bad file is named by every rank the same way.
#pragma once

#include <string>

#include "vtklfc/core/volume.h"
#include "vtklfc/distributed/mpi_session.h"
#include "vtklfc/io/zstack_reader.h"

namespace lfc::dist {

/// Collective over the node. The volume's storage belongs to `mpi` (freed when the session
/// ends), so the volume must not outlive it. The memory limit applies to the one copy.
/// Throws as lfc::io::read_stack.
VolumePtr read_stack_on_node(MpiSession& mpi, const std::string& path,
                             const io::ReadOptions& options = {});

}  // namespace lfc::dist
