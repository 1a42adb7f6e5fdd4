# The work split (no MPI) always; the mpirun build test when lfcvr is built with MPI.
lfc_add_test(distributed_work_split_test SOURCES work_split_test.cpp LIBS lfc_distributed
             LABELS distributed)
if(LFC_HAVE_MPI AND TARGET lfcvr)
  lfc_add_test(distributed_mpi_build_test
               SOURCES mpi_build_test.cpp ${PROJECT_SOURCE_DIR}/tests/support/xvfb_environment.cpp
               LIBS lfc_io LABELS distributed XVFB)
  add_dependencies(distributed_mpi_build_test lfcvr)
  find_program(LFC_MPIRUN NAMES mpirun mpiexec)
  target_compile_definitions(distributed_mpi_build_test PRIVATE
    LFCVR_BINARY="$<TARGET_FILE:lfcvr>" LFC_MPIRUN="${LFC_MPIRUN}")
endif()
