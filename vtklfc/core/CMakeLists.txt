# lfc_core: pure C++17 + GLM. No VTK, Qt or CUDA; builds and is tested everywhere.
# Each subfolder adds its sources with target_sources(lfc_core PRIVATE ...).
add_library(lfc_core
  atomic_file.cpp
  error.cpp
  volume.cpp
  view.cpp
  worker_pool.cpp
)
target_include_directories(lfc_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfc_core PUBLIC lfc_glm Threads::Threads PRIVATE lfc_json)
lfc_target_defaults(lfc_core)

add_subdirectory(lightfield)  # parameterizations, pages, ray sampling, page testing
add_subdirectory(cache)       # cache state machine, strategies, budgets
add_subdirectory(metrics)     # SSIM, missing-contribution statistics
add_subdirectory(trace)       # navigation traces
add_subdirectory(compositor)  # per-pixel LOD compositor, source-colour view
