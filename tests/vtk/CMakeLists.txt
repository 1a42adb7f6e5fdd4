# Rendering tests start their own Xvfb when DISPLAY is unset (tests/support).
lfc_add_tests_in_folder(vtk LIBS vtklfc lfc_io XVFB
  EXTRA_SOURCES ${PROJECT_SOURCE_DIR}/tests/support/xvfb_environment.cpp)
