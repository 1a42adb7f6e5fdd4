#include "vtklfc/distributed/mpi_session.h"

#include <cstdio>
#include <cstdlib>

#include "vtklfc/core/error.h"

namespace lfc::dist {

void check_mpi(int rc, const char* what) {
  if (rc == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int n = 0;
  MPI_Error_string(rc, text, &n);
  throw Error(std::string(what) + ": " + std::string(text, std::size_t(n)));
}

MpiSession::MpiSession() {
  int initialised = 0;
  MPI_Initialized(&initialised);
  LFC_CHECK_MSG(!initialised, "MPI is already initialised in this process");
  if (MPI_Init(nullptr, nullptr) != MPI_SUCCESS) throw Error("MPI_Init failed");
  // Errors come back as codes (turned into exceptions, then abort_job) instead of
  // MPI's default abort without context.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  char name[MPI_MAX_PROCESSOR_NAME];
  int n = 0;
  MPI_Get_processor_name(name, &n);
  host_.assign(name, std::size_t(n));
  check_mpi(
      MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node_comm_),
      "MPI_Comm_split_type");
  MPI_Comm_rank(node_comm_, &node_rank_);
  MPI_Comm_size(node_comm_, &node_size_);
  int leader = node_rank_ == 0 ? 1 : 0;
  check_mpi(MPI_Allreduce(&leader, &node_count_, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD),
            "counting nodes");
}

MpiSession::~MpiSession() {
  for (MPI_Win& w : windows_) MPI_Win_free(&w);
  if (node_comm_ != MPI_COMM_NULL) MPI_Comm_free(&node_comm_);
  MPI_Finalize();
}

MpiSession::SharedBytes MpiSession::node_shared_bytes(std::size_t bytes) {
  void* base = nullptr;
  MPI_Win win = MPI_WIN_NULL;
  const MPI_Aint mine = node_rank_ == 0 ? MPI_Aint(bytes) : 0;
  check_mpi(MPI_Win_allocate_shared(mine, 1, MPI_INFO_NULL, node_comm_, &base, &win),
            ("allocating " + std::to_string(bytes) + " bytes of node-shared memory").c_str());
  windows_.push_back(win);
  MPI_Aint size = 0;
  int unit = 0;
  check_mpi(MPI_Win_shared_query(win, 0, &size, &unit, &base), "MPI_Win_shared_query");
  LFC_CHECK_MSG(std::size_t(size) == bytes,
                "node-shared window of " << size << " bytes, asked for " << bytes);
  return {static_cast<std::byte*>(base), win};
}

void MpiSession::abort_job(const std::string& what, int code) const {
  std::fprintf(stderr, "lfcvr: error: rank %d of %d (%s): %s\n", rank_, size_, host_.c_str(),
               what.c_str());
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);  // MPI_Abort does not return; this is for the compiler
}

}  // namespace lfc::dist
