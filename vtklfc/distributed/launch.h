// Whether this process was started by an MPI launcher, read from the environment that
// launchers set (OpenMPI's mpirun: OMPI_COMM_WORLD_SIZE; MPICH/Hydra and Slurm's PMI:
// PMI_SIZE; PMIx launchers such as srun --mpi=pmix: PMIX_RANK). A plain `lfcvr ...` never
// initialises MPI, so it behaves as a build without MPI does. No MPI here; builds everywhere.
#pragma once

namespace lfc::dist {

/// True when one of the launchers' variables is set.
bool launched_by_mpi();
/// The job's rank count as the launcher states it (OMPI_COMM_WORLD_SIZE, PMI_SIZE,
/// SLURM_NTASKS); 0 when not launched by MPI or the launcher does not say.
int launched_world_size();

}  // namespace lfc::dist
