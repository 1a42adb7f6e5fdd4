# lfcvr: light-field-cached volume rendering of microscope z-stacks.
cmake_minimum_required(VERSION 3.22)
# C is enabled because VTK's CMake config needs it (its MPI target).
project(lfcvr VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(LFC_WITH_IO "Build lfc_io (libtiff, libpng)" ON)
option(LFC_WITH_VTK "Build the VTK adapter (vtklfc)" ON)
option(LFC_WITH_QT "Build the Qt viewer" ON)
set(LFC_WITH_CUDA "AUTO" CACHE STRING "Build lfc_cuda: AUTO (if nvcc is found), ON, OFF")
option(LFC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(LFC_BUILD_BENCHMARKS "Build the benchmarks (bench/ and the lfcvr bench commands)" ON)
option(LFC_SANITIZE "Build with AddressSanitizer + UBSan" OFF)
option(LFC_BUILD_FUZZERS "Build the libFuzzer target of the z-stack reader (clang)" OFF)
# The GPU machine has no GLM or GoogleTest packages: these let a copy of their sources be used.
set(LFC_GLM_INCLUDE_DIR "" CACHE PATH "Directory that holds glm/glm.hpp (empty: find_package)")
set(LFC_GTEST_SOURCE_DIR "" CACHE PATH "GoogleTest source tree (empty: find_package(GTest))")

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(LfcHelpers)
include(LfcDependencies)

add_subdirectory(vtklfc)
if(LFC_HAVE_CUDA)
  add_subdirectory(cuda)
endif()
if(LFC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
add_subdirectory(app)
if(LFC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  include(LfcArchitecture)
  lfc_write_link_lines(${CMAKE_BINARY_DIR}/arch_link_lines.txt)
endif()

message(STATUS "lfcvr: io=${LFC_WITH_IO} vtk=${LFC_WITH_VTK} qt=${LFC_WITH_QT} cuda=${LFC_HAVE_CUDA} mpi=${LFC_HAVE_MPI} "
               "tests=${LFC_BUILD_TESTS} sanitize=${LFC_SANITIZE}")
