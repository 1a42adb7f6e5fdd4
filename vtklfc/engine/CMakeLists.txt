# lfc_engine: the LFCVR loop (page store, cache, strategy, idle-time rendering,
# compositor) and the headless session. No VTK, no Qt: the volume renderer is reached
# through volume_renderer.h, which vtklfc/vtk implements. CUDA backend when lfc_cuda is built.
add_library(lfc_engine
  backends.cpp
  cpu_backend.cpp
  engine.cpp
  idle_bands.cpp
  session.cpp
  view_check.cpp
)
target_include_directories(lfc_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfc_engine PUBLIC lfc_core)
lfc_target_defaults(lfc_engine)
