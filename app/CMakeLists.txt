# The lfcvr command line (and, with Qt, the viewer). Each subcommand lives in its own
# file under cli/ and registers itself from main.cpp.
set(LFC_CLI11_INCLUDE_DIR "" CACHE PATH "Directory that holds CLI/CLI.hpp (empty: find_package)")
if(LFC_CLI11_INCLUDE_DIR)
  add_library(lfc_cli11 INTERFACE)
  target_include_directories(lfc_cli11 SYSTEM INTERFACE ${LFC_CLI11_INCLUDE_DIR})
else()
  find_package(CLI11 REQUIRED)
  add_library(lfc_cli11 INTERFACE)
  target_link_libraries(lfc_cli11 INTERFACE CLI11::CLI11)
endif()

# Every cli/cmd_<area>_*.cpp is a subcommand; the area says which library it needs.
file(GLOB LFCVR_CORE_COMMANDS CONFIGURE_DEPENDS cli/cmd_core_*.cpp)
file(GLOB LFCVR_IO_COMMANDS CONFIGURE_DEPENDS cli/cmd_io_*.cpp)
file(GLOB LFCVR_VTK_COMMANDS CONFIGURE_DEPENDS cli/cmd_vtk_*.cpp)
file(GLOB LFCVR_CUDA_COMMANDS CONFIGURE_DEPENDS cli/cmd_cuda_*.cpp)
# cmd_<area>_bench_*.cpp are the `lfcvr bench` commands: built only with the benchmarks.
if(NOT LFC_BUILD_BENCHMARKS)
  foreach(area CORE IO VTK CUDA)
    list(FILTER LFCVR_${area}_COMMANDS EXCLUDE REGEX "/cmd_[a-z]+_bench_[^/]*\\.cpp$")
  endforeach()
endif()
# cmd_bench_*.cpp need lfc_bench, cmd_cudabench_*.cpp lfc_cuda_bench: benchmark code stays
# out of the product libraries and these commands exist only with LFC_BUILD_BENCHMARKS.
file(GLOB LFCVR_BENCH_COMMANDS CONFIGURE_DEPENDS cli/cmd_bench_*.cpp)
file(GLOB LFCVR_CUDABENCH_COMMANDS CONFIGURE_DEPENDS cli/cmd_cudabench_*.cpp)
set(LFCVR_SOURCES cli/main.cpp ${LFCVR_CORE_COMMANDS})
set(LFCVR_LIBS lfc_core lfc_engine lfc_cli11 lfc_json)
set(LFCVR_DEFS "")
if(LFC_WITH_IO)
  list(APPEND LFCVR_LIBS lfc_io)
  list(APPEND LFCVR_SOURCES ${LFCVR_IO_COMMANDS})
  list(APPEND LFCVR_DEFS LFC_HAVE_IO=1)
endif()
if(LFC_WITH_VTK)
  list(APPEND LFCVR_LIBS vtklfc lfc_distributed)
  list(APPEND LFCVR_SOURCES ${LFCVR_VTK_COMMANDS})
  list(APPEND LFCVR_DEFS LFC_HAVE_VTK=1)
endif()
if(LFC_HAVE_MPI)
  list(APPEND LFCVR_LIBS lfc_mpi)
endif()
if(LFC_HAVE_CUDA)
  list(APPEND LFCVR_LIBS lfc_cuda)
  list(APPEND LFCVR_SOURCES ${LFCVR_CUDA_COMMANDS})
  list(APPEND LFCVR_DEFS LFC_HAVE_CUDA=1)
endif()
if(TARGET lfc_bench)
  list(APPEND LFCVR_LIBS lfc_bench)
  list(APPEND LFCVR_SOURCES ${LFCVR_BENCH_COMMANDS})
  list(APPEND LFCVR_DEFS LFC_HAVE_BENCH=1)
endif()
if(TARGET lfc_cuda_bench)
  list(APPEND LFCVR_LIBS lfc_cuda_bench)
  list(APPEND LFCVR_SOURCES ${LFCVR_CUDABENCH_COMMANDS})
endif()

add_executable(lfcvr ${LFCVR_SOURCES})
target_link_libraries(lfcvr PRIVATE ${LFCVR_LIBS})
target_compile_definitions(lfcvr PRIVATE ${LFCVR_DEFS})
lfc_target_defaults(lfcvr)

# The commit a report names: `git describe` at build time (cmake/LfcGitDescribe.cmake).
set(LFC_GIT_DESCRIBE_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/lfc_git_describe.h)
add_custom_target(lfc_git_describe
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${LFC_GIT_DESCRIBE_HEADER}
          -P ${PROJECT_SOURCE_DIR}/cmake/LfcGitDescribe.cmake
  BYPRODUCTS ${LFC_GIT_DESCRIBE_HEADER}
  COMMENT "git describe for lfcvr report")
add_dependencies(lfcvr lfc_git_describe)
target_include_directories(lfcvr PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# The Qt viewer is its own program (lfcvr-view, beside lfcvr): the command line links no Qt.
if(LFC_WITH_QT)
  add_subdirectory(viewer)
endif()
