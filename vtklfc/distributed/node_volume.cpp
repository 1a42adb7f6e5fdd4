#include "vtklfc/distributed/node_volume.h"

#include <cstdint>
#include <memory>

#include "vtklfc/core/error.h"

namespace lfc::dist {

VolumePtr read_stack_on_node(MpiSession& mpi, const std::string& path,
                             const io::ReadOptions& options) {
  io::StackReader reader(path, options);
  const VolumeGrid grid = reader.grid();
  const VoxelType type = reader.type();
  const std::size_t bytes = Volume::bytes_for(grid, type);  // shape checks first
  const std::uint64_t limit =
      options.memory_limit ? options.memory_limit : io::default_memory_limit();
  if (bytes > limit)
    throw Error(path + ": reading needs " + std::to_string(bytes >> 20) +
                " MiB for the volume, over the memory limit of " + std::to_string(limit >> 20) +
                " MiB; read a reduced stack or raise the limit");
  const MpiSession::SharedBytes shared = mpi.node_shared_bytes(bytes);
  // Node rank 0 writes inside a passive epoch; sync, barrier, sync makes its stores
  // visible to the other ranks' loads (MPI-3 shared-memory windows, unified model).
  check_mpi(MPI_Win_lock_all(MPI_MODE_NOCHECK, shared.window), "MPI_Win_lock_all");
  if (mpi.node_rank() == 0) {
    const std::size_t slice = reader.slice_bytes();
    for (std::int64_t z = 0; z < grid.nz; ++z) {
      reader.read_slice(z, shared.data + std::size_t(z) * slice);
      if (options.progress && !options.progress(z + 1, grid.nz)) throw Cancelled();
    }
  }
  MPI_Win_sync(shared.window);
  check_mpi(MPI_Barrier(mpi.node()), "waiting for the node's stack reader");
  MPI_Win_sync(shared.window);
  MPI_Win_unlock_all(shared.window);
  // The window belongs to the session: the volume only points into it.
  return std::make_shared<Volume>(grid, type,
                                  std::shared_ptr<std::byte>(shared.data, [](std::byte*) {}));
}

}  // namespace lfc::dist
