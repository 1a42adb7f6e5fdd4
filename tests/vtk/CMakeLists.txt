# Rendering tests start their own Xvfb when DISPLAY is unset (tests/support).
lfc_add_tests_in_folder(vtk LIBS vtklfc lfc_io XVFB
  EXTRA_SOURCES ${PROJECT_SOURCE_DIR}/tests/support/xvfb_environment.cpp)
# The command-line test runs the built lfcvr.
if(TARGET vtk_cli_render_test)
  add_dependencies(vtk_cli_render_test lfcvr)
  target_compile_definitions(vtk_cli_render_test PRIVATE LFCVR_BINARY="$<TARGET_FILE:lfcvr>")
endif()
if(TARGET vtk_cli_lightfield_test)
  add_dependencies(vtk_cli_lightfield_test lfcvr)
  target_compile_definitions(vtk_cli_lightfield_test PRIVATE LFCVR_BINARY="$<TARGET_FILE:lfcvr>")
endif()
if(TARGET vtk_cli_bench_pipeline_test)
  add_dependencies(vtk_cli_bench_pipeline_test lfcvr)
  target_compile_definitions(vtk_cli_bench_pipeline_test PRIVATE LFCVR_BINARY="$<TARGET_FILE:lfcvr>")
endif()
