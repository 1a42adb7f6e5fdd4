# Light-field builds spread over MPI ranks. lfc_distributed (the work split and launcher
# detection) needs only lfc_core and always builds; lfc_mpi (the MPI session, the stack
# shared per node, the distributed build) needs MPI and VTK and builds when LFC_HAVE_MPI.
add_library(lfc_distributed work_split.cpp launch.cpp)
target_include_directories(lfc_distributed PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfc_distributed PUBLIC lfc_core)
lfc_target_defaults(lfc_distributed)

if(LFC_HAVE_MPI)
  add_library(lfc_mpi mpi_session.cpp node_volume.cpp distributed_build.cpp)
  target_link_libraries(lfc_mpi PUBLIC lfc_distributed vtklfc lfc_io MPI::MPI_C)
  # The C API only: no deprecated C++ bindings (their headers warn under -Wextra).
  target_compile_definitions(lfc_mpi PUBLIC LFC_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  lfc_target_defaults(lfc_mpi)
endif()
