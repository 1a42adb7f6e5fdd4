# Sources of lfc_core/lightfield (added to lfc_core with target_sources).
target_sources(lfc_core PRIVATE
  camera_index.cpp
  camera_layout.cpp
  depth_field.cpp
  depth_render.cpp
  light_field.cpp
  light_field_page_query.cpp
  page_layout.cpp
  page_ray_weights.cpp
  page_store.cpp
  page_testing.cpp
  ray_sampling_cpu.cpp
  render_params.cpp
  tile_candidates.cpp
  view_check.cpp
)

