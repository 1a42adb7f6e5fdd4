#include "vtklfc/distributed/launch.h"

#include <algorithm>
#include <cstdlib>

namespace lfc::dist {

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

int launched_world_size() {
  if (!launched_by_mpi()) return 0;
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_NTASKS"})
    if (const char* s = std::getenv(v)) return std::max(0, std::atoi(s));
  return 0;
}

}  // namespace lfc::dist
