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
find_package(nlohmann_json QUIET)

if(LFC_WITH_IO)
  find_package(TIFF REQUIRED)
  find_package(PNG REQUIRED)
endif()

if(LFC_WITH_VTK)
  find_package(VTK REQUIRED COMPONENTS
    CommonCore CommonDataModel CommonMath CommonTransforms RenderingCore RenderingOpenGL2
    RenderingVolume RenderingVolumeOpenGL2 InteractionStyle IOImage ImagingCore)
endif()

if(LFC_WITH_QT)
  if(NOT LFC_WITH_VTK)
    message(FATAL_ERROR "LFC_WITH_QT needs LFC_WITH_VTK")
  endif()
  find_package(Qt5 REQUIRED COMPONENTS Widgets)
  find_package(VTK REQUIRED COMPONENTS GUISupportQt)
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
    add_library(GTest::gtest ALIAS gtest)
    add_library(GTest::gtest_main ALIAS gtest_main)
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
