# The Qt viewer's tests (QtTest events under Xvfb, started by tests/support when DISPLAY is
# unset). One case at a time (SERIAL): each opens windows and GL contexts, and one measures
# the event loop's latency, which a test running beside it would distort.
lfc_add_tests_in_folder(viewer LIBS lfc_viewer Qt5::Test TIFF::TIFF XVFB SERIAL
  EXTRA_SOURCES ${PROJECT_SOURCE_DIR}/tests/support/xvfb_environment.cpp)
# The command-line test runs the built lfcvr, which runs lfcvr-view (tests/support/cli_run.h).
if(TARGET viewer_cli_view_test)
  add_dependencies(viewer_cli_view_test lfcvr lfcvr-view)
  target_compile_definitions(viewer_cli_view_test PRIVATE LFCVR_BINARY="$<TARGET_FILE:lfcvr>")
endif()
