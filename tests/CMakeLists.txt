# One GoogleTest executable per module: tests/<area>/<module>_test.cpp becomes the
# executable <area>_<module>_test, linked against that area's library. Test names follow
# `TEST(Module, Behaviour)` and every TEST is its own ctest case.
add_subdirectory(core)
add_subdirectory(engine)
if(LFC_WITH_IO)
  add_subdirectory(io)
endif()
if(LFC_WITH_IO)
  add_subdirectory(app)
endif()
if(LFC_WITH_VTK)
  add_subdirectory(vtk)
endif()
add_subdirectory(distributed)
if(LFC_HAVE_CUDA)
  add_subdirectory(cuda)
endif()
# Architecture checks (README "Architecture"): includes, link lines, Qt, benchmarks.
add_subdirectory(arch)
if(LFC_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
