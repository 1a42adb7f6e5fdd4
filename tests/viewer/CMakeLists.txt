# The Qt viewer's tests (QtTest events under Xvfb, started by tests/support when DISPLAY is
# unset). One case at a time (SERIAL): each opens windows and GL contexts, and one measures
# the event loop's latency, which a test running beside it would distort.
lfc_add_tests_in_folder(viewer LIBS lfc_viewer Qt5::Test TIFF::TIFF XVFB SERIAL
  EXTRA_SOURCES ${PROJECT_SOURCE_DIR}/tests/support/xvfb_environment.cpp)
