# Sources of lfc_core/lightfield (added to lfc_core with target_sources).
target_sources(lfc_core PRIVATE
  camera_index.cpp
  camera_layout.cpp
  light_field.cpp
  light_field_page_query.cpp
  page_layout.cpp
  page_ray_weights.cpp
  page_store.cpp
  page_testing.cpp
  ray_sampling_cpu.cpp
  render_params.cpp
  tile_candidates.cpp
)

if(LFC_BUILD_BENCHMARKS)
  # Page testing and CPU ray sampling timings at 1280x720 (see the file comment).
  add_executable(lfc_bench_lightfield bench_lightfield.cpp)
  target_link_libraries(lfc_bench_lightfield PRIVATE lfc_core)
  lfc_target_defaults(lfc_bench_lightfield)
endif()
