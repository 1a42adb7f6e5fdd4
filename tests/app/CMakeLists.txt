# Tests of the lfcvr executable itself: they run it as a child process, the way users do,
# and check exit codes, messages, time and memory.
lfc_add_tests_in_folder(app LIBS lfc_core lfc_json EXTRA_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/run_child.cpp
  BENCH_TESTS cli_bench_strategies_test)
file(GLOB app_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${app_tests})
  get_filename_component(stem ${src} NAME_WE)
  if(NOT TARGET app_${stem})
    continue()  # a benchmark test in a build without benchmarks
  endif()
  target_compile_definitions(app_${stem} PRIVATE LFCVR_EXE="$<TARGET_FILE:lfcvr>")
  add_dependencies(app_${stem} lfcvr)
endforeach()

# The strategy study's script in its small version (two traces, 40 frames, a 2 ms budget):
# the study stays reproducible by one command.
if(TARGET lfc_bench)
  add_test(NAME app_bench_strategies_script
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/bench-strategies.sh quick
                   ${CMAKE_CURRENT_BINARY_DIR}/bench-strategies-quick)
  set_tests_properties(app_bench_strategies_script PROPERTIES
    ENVIRONMENT "LFCVR=$<TARGET_FILE:lfcvr>" LABELS app TIMEOUT 600
    PASS_REGULAR_EXPRESSION "\\| jump-every-5 \\| 2ms \\| [0-9.]+ / [0-9.]+ \\|")
endif()
