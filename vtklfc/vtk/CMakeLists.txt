# vtklfc: VTK adapter (volume scene, full-resolution and preview rendering, page
# rendering, light-field builds). Depends on lfc_core and VTK; never on Qt. VTK is a public
# dependency: the scene hands out vtkImageData and vtkVolumeProperty (the viewer uses them).
find_package(X11 REQUIRED)
add_library(vtklfc
  offscreen_renderer.cpp
  transfer_function.cpp
  volume_scene.cpp
  x_display.cpp
)
target_include_directories(vtklfc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vtklfc PUBLIC lfc_core ${LFC_VTK_LIBRARIES} PRIVATE X11::X11)
lfc_target_defaults(vtklfc)
vtk_module_autoinit(TARGETS vtklfc MODULES ${LFC_VTK_LIBRARIES})
# Light-field pages through the VTK scene, complete builds, the SSIM-vs-cameras curve.
target_sources(vtklfc PRIVATE page_renderer.cpp lightfield_build.cpp lightfield_fit.cpp
                              lightfield_views.cpp)
# The engine's volume renderer (engine/volume_renderer.h) through VTK.
target_sources(vtklfc PRIVATE vtk_volume_renderer.cpp)
target_link_libraries(vtklfc PUBLIC lfc_engine)
# Opening a stack (lfc_io's reader) into a scene.
if(LFC_WITH_IO)
  target_sources(vtklfc PRIVATE stack_scene.cpp scene_store.cpp)
  target_link_libraries(vtklfc PUBLIC lfc_io)
endif()
