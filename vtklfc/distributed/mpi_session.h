// One MPI job from this process's side: MPI_Init on construction, MPI_Finalize on
// destruction, this rank's place in the world and on its node (ranks that share memory,
// from MPI_Comm_split_type), node-shared memory windows, and the one way out of a failed
// job: print a one-line error that names the rank and host, then MPI_Abort, so that no rank
// waits forever on one that has given up. Plain MPI (the C API of Debian's OpenMPI):
// vtkMPIController offers rank, size and point-to-point messages but no shared-memory
// windows or node communicator, which the per-node stack needs (docs/distributed.md).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <mpi.h>

namespace lfc::dist {

class MpiSession {
 public:
  /// Initialises MPI (once per process). Throws lfc::Error when MPI cannot start.
  MpiSession();
  /// Frees the shared windows and finalises MPI; every rank must get here (a failed rank
  /// calls abort_job instead).
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Rank among the ranks of this node, and their number.
  int node_rank() const { return node_rank_; }
  int node_size() const { return node_size_; }
  /// Number of nodes (ranks with node_rank() == 0).
  int node_count() const { return node_count_; }
  const std::string& host() const { return host_; }
  MPI_Comm world() const { return MPI_COMM_WORLD; }
  MPI_Comm node() const { return node_comm_; }

  /// Memory shared by the ranks of a node, and its window (for MPI_Win_sync).
  struct SharedBytes {
    std::byte* data = nullptr;
    MPI_Win window = MPI_WIN_NULL;
  };
  /// Collective over the node: `bytes` of memory shared by its ranks, allocated once (by
  /// node rank 0) and mapped into every rank; valid until the session ends. Every rank of
  /// the node passes the same `bytes`.
  SharedBytes node_shared_bytes(std::size_t bytes);

  /// Prints "lfcvr: error: rank R of N (HOST): what" to stderr and aborts the whole job
  /// with `code` (mpirun exits non-zero and stops every rank).
  [[noreturn]] void abort_job(const std::string& what, int code) const;

 private:
  int rank_ = 0, size_ = 1, node_rank_ = 0, node_size_ = 1, node_count_ = 1;
  std::string host_;
  MPI_Comm node_comm_ = MPI_COMM_NULL;
  std::vector<MPI_Win> windows_;
};

/// Throws lfc::Error "<what>: <MPI error string>" when `rc` is not MPI_SUCCESS.
void check_mpi(int rc, const char* what);

}  // namespace lfc::dist
