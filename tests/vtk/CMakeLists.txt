# Rendering tests start their own Xvfb when DISPLAY is unset (tests/support).
lfc_add_tests_in_folder(vtk LIBS vtklfc lfc_io XVFB
  EXTRA_SOURCES ${PROJECT_SOURCE_DIR}/tests/support/xvfb_environment.cpp)
# The command-line tests run the built lfcvr (tests/support/cli_run.h).
foreach(test vtk_cli_render_test vtk_cli_lightfield_test vtk_cli_bench_pipeline_test
             vtk_cli_session_test vtk_cli_report_test)
  if(TARGET ${test})
    add_dependencies(${test} lfcvr)
    target_compile_definitions(${test} PRIVATE LFCVR_BINARY="$<TARGET_FILE:lfcvr>")
  endif()
endforeach()
