# The Qt viewer: lfc_viewer (the window, its loop, the session it drives) and the program
# lfcvr-view, which `lfcvr view` runs. Qt is linked here and nowhere else.
set(CMAKE_AUTOMOC ON)
set(CMAKE_AUTORCC ON)
add_library(lfc_viewer STATIC
  frame_overlay.cpp frame_widget.cpp stack_loader.cpp viewer_session.cpp
  viewer_window.cpp viewer_loop.cpp viewer_panels.cpp
  ${PROJECT_SOURCE_DIR}/shaders/shaders.qrc)  # the frame's GLSL presenter
target_link_libraries(lfc_viewer PUBLIC vtklfc lfc_engine lfc_io lfc_core ${LFC_VTK_QT_LIBRARIES})
lfc_target_defaults(lfc_viewer)
# Qt's `slots`/`signals`/`emit` macros would clash with names in the core (PageStore::slots).
target_compile_definitions(lfc_viewer PUBLIC QT_NO_KEYWORDS)

add_executable(lfcvr-view main.cpp)
target_link_libraries(lfcvr-view PRIVATE lfc_viewer lfc_cli11 X11::X11)
lfc_target_defaults(lfcvr-view)
# Beside lfcvr, where `lfcvr view` looks for it.
set_target_properties(lfcvr-view PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/app)
vtk_module_autoinit(TARGETS lfc_viewer lfcvr-view MODULES ${LFC_VTK_LIBRARIES})
