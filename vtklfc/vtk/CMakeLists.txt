# vtklfc: VTK adapter (volume scene, full-resolution and preview rendering, page
# rendering, idle-time filler). Depends on lfc_core and VTK; no Qt.
add_library(vtklfc
  placeholder.cpp
)
target_include_directories(vtklfc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vtklfc PUBLIC lfc_core PRIVATE ${VTK_LIBRARIES})
lfc_target_defaults(vtklfc)
vtk_module_autoinit(TARGETS vtklfc MODULES ${VTK_LIBRARIES})
