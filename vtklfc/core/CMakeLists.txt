# lfc_core: pure C++17 + GLM. No VTK, Qt or CUDA; builds and is tested everywhere.
add_library(lfc_core
  error.cpp
  volume.cpp
  view.cpp
)
target_include_directories(lfc_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfc_core PUBLIC lfc_glm Threads::Threads)
lfc_target_defaults(lfc_core)
