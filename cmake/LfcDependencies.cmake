# Finds the libraries each optional part needs; a part whose libraries are missing is an
# error when asked for explicitly, so a build never silently drops a component.

if(LFC_GLM_INCLUDE_DIR)
  add_library(lfc_glm INTERFACE)
  target_include_directories(lfc_glm SYSTEM INTERFACE ${LFC_GLM_INCLUDE_DIR})
else()
  find_package(glm REQUIRED)
  add_library(lfc_glm INTERFACE)
  target_link_libraries(lfc_glm INTERFACE glm::glm)
endif()
# Radians everywhere, no deprecated experimental extensions.
target_compile_definitions(lfc_glm INTERFACE GLM_FORCE_RADIANS GLM_ENABLE_EXPERIMENTAL)

find_package(Threads REQUIRED)
set(LFC_JSON_INCLUDE_DIR "" CACHE PATH "Directory that holds nlohmann/json.hpp (empty: find_package)")
add_library(lfc_json INTERFACE)
if(LFC_JSON_INCLUDE_DIR)
  target_include_directories(lfc_json SYSTEM INTERFACE ${LFC_JSON_INCLUDE_DIR})
else()
  find_package(nlohmann_json 3 REQUIRED)
  target_link_libraries(lfc_json INTERFACE nlohmann_json::nlohmann_json)
endif()

if(LFC_WITH_IO)
  find_package(TIFF REQUIRED)
  find_package(PNG REQUIRED)
endif()

# One find_package(VTK) with every component: a second call would replace VTK_LIBRARIES.
# The adapter (vtklfc) links LFC_VTK_LIBRARIES, the components it uses. Qt belongs to the
# viewer target alone (README "Architecture"), so the CLI and the tests link no Qt
# (tests/arch checks lfcvr with ldd); the viewer draws its frames itself (shaders/), with
# no VTK Qt widget.
if(LFC_WITH_QT AND NOT LFC_WITH_VTK)
  message(FATAL_ERROR "LFC_WITH_QT needs LFC_WITH_VTK")
endif()
if(LFC_WITH_VTK AND NOT LFC_WITH_IO)
  message(FATAL_ERROR "LFC_WITH_VTK needs LFC_WITH_IO")
endif()
if(LFC_WITH_VTK)
  set(lfc_vtk_components
    CommonCore CommonDataModel CommonMath CommonTransforms RenderingCore RenderingOpenGL2
    RenderingVolume RenderingVolumeOpenGL2 InteractionStyle IOImage ImagingCore)
  set(lfc_vtk_find ${lfc_vtk_components})
  if(LFC_WITH_QT)
    find_package(Qt5 REQUIRED COMPONENTS Widgets Test)
  endif()
  find_package(VTK REQUIRED COMPONENTS ${lfc_vtk_find})
  set(LFC_VTK_LIBRARIES "")
  foreach(c ${lfc_vtk_components})
    list(APPEND LFC_VTK_LIBRARIES VTK::${c})
  endforeach()
  # For the viewer target: Qt.
  if(LFC_WITH_QT)
    set(LFC_VTK_QT_LIBRARIES Qt5::Widgets)
  endif()
endif()

# MPI (distributed light-field builds): detected, never required unless asked for; only
# with VTK, since what it distributes is VTK rendering.
set(LFC_WITH_MPI "AUTO" CACHE STRING "Build lfc_mpi (mpirun lfcvr lightfield build): AUTO, ON, OFF")
set(LFC_HAVE_MPI OFF)
if(LFC_WITH_VTK AND NOT LFC_WITH_MPI STREQUAL "OFF")
  find_package(MPI COMPONENTS C QUIET)
  if(MPI_C_FOUND)
    set(LFC_HAVE_MPI ON)
  elseif(LFC_WITH_MPI STREQUAL "ON")
    message(FATAL_ERROR "LFC_WITH_MPI=ON but no MPI was found (Debian: libopenmpi-dev)")
  endif()
elseif(LFC_WITH_MPI STREQUAL "ON")
  message(FATAL_ERROR "LFC_WITH_MPI=ON needs LFC_WITH_VTK")
endif()

# CUDA: detected, never required unless asked for. CMAKE_CUDA_ARCHITECTURES must be set
# before enable_language: unset gives 75, and `native` fails on a machine without a GPU.
set(LFC_HAVE_CUDA OFF)
if(NOT LFC_WITH_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)
    endif()
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 17)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    set(LFC_HAVE_CUDA ON)
  elseif(LFC_WITH_CUDA STREQUAL "ON")
    message(FATAL_ERROR "LFC_WITH_CUDA=ON but no CUDA compiler was found")
  endif()
endif()

if(LFC_BUILD_TESTS)
  if(LFC_GTEST_SOURCE_DIR)
    set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
    add_subdirectory(${LFC_GTEST_SOURCE_DIR} ${CMAKE_BINARY_DIR}/_googletest EXCLUDE_FROM_ALL)
    if(NOT TARGET GTest::gtest)
      add_library(GTest::gtest ALIAS gtest)
      add_library(GTest::gtest_main ALIAS gtest_main)
    endif()
  else()
    find_package(GTest REQUIRED)
  endif()
  include(GoogleTest)
endif()

# Third-party test data (../shared/data beside the checkout); never copied into the repo.
set(LFC_SHARED_DATA_DIR "" CACHE PATH "Folder with stacks/, formats/ and bad/ (empty: search)")
if(NOT LFC_SHARED_DATA_DIR)
  foreach(candidate "${PROJECT_SOURCE_DIR}/../shared/data" "/work/shared/data")
    if(EXISTS "${candidate}/README.md")
      get_filename_component(LFC_SHARED_DATA_DIR "${candidate}" ABSOLUTE)
      break()
    endif()
  endforeach()
endif()
if(NOT LFC_SHARED_DATA_DIR)
  message(WARNING "shared test data not found: tests that read it will be skipped")
endif()
