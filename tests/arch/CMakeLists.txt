# The architecture checks (README "Architecture"): includes and link lines against the
# map, no Qt in the command line, no benchmark code without LFC_BUILD_BENCHMARKS.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME arch_includes_and_links_follow_the_readme_map
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_architecture.py
                   --source-dir ${PROJECT_SOURCE_DIR}
                   --link-lines ${CMAKE_BINARY_DIR}/arch_link_lines.txt)
  set_tests_properties(arch_includes_and_links_follow_the_readme_map PROPERTIES LABELS arch)
endif()

# The command line and the VTK tests link no Qt (the viewer target, when there is one, is
# a separate program). Both targets are defined before this folder is added.
find_program(LFC_LDD ldd)
foreach(target lfcvr vtk_offscreen_renderer_test)
  if(LFC_LDD AND TARGET ${target})
    add_test(NAME arch_${target}_links_no_qt
             COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:${target}> -DTARGET=${target}
                     -DBUILD_DIR=${CMAKE_BINARY_DIR} "-DGENERATOR=${CMAKE_GENERATOR}"
                     -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM} -P
                     ${CMAKE_CURRENT_SOURCE_DIR}/check_no_qt.cmake)
    set_tests_properties(arch_${target}_links_no_qt PROPERTIES LABELS arch)
  endif()
endforeach()

# A configure without benchmarks, with this build's component options (seconds: no build).
set(component_options
  -DLFC_WITH_IO=${LFC_WITH_IO} -DLFC_WITH_VTK=${LFC_WITH_VTK} -DLFC_WITH_QT=${LFC_WITH_QT}
  -DLFC_WITH_CUDA=${LFC_WITH_CUDA} -DLFC_BUILD_TESTS=ON)
foreach(var LFC_GLM_INCLUDE_DIR LFC_JSON_INCLUDE_DIR LFC_CLI11_INCLUDE_DIR LFC_GTEST_SOURCE_DIR
            CMAKE_CUDA_ARCHITECTURES CMAKE_CUDA_COMPILER)
  if(${var})
    list(APPEND component_options -D${var}=${${var}})
  endif()
endforeach()
string(REPLACE ";" "\\;" component_options "${component_options}")
# Benchmark code still compiled into a product library (reported on every run; the test
# fails once a file here is no longer compiled, so this list cannot outlive a move): none
# since the cache benchmarks moved to bench/cache.
set(pending_benchmark_moves "")
string(REPLACE ";" "," pending_benchmark_moves "${pending_benchmark_moves}")
add_test(NAME arch_no_benchmark_code_without_benchmarks
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 "-DPENDING=${pending_benchmark_moves}"
                 -DBUILD_DIR=${CMAKE_BINARY_DIR}/arch-no-benchmarks "-DGENERATOR=${CMAKE_GENERATOR}"
                 "-DOPTIONS=${component_options}" -P
                 ${CMAKE_CURRENT_SOURCE_DIR}/check_no_benchmarks.cmake)
set_tests_properties(arch_no_benchmark_code_without_benchmarks PROPERTIES LABELS arch TIMEOUT 300)
