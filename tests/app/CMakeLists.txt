# Tests of the lfcvr executable itself: they run it as a child process, the way users do,
# and check exit codes, messages, time and memory.
lfc_add_tests_in_folder(app LIBS lfc_core lfc_json EXTRA_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/run_child.cpp)
file(GLOB app_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${app_tests})
  get_filename_component(stem ${src} NAME_WE)
  if(NOT TARGET app_${stem})
    continue()  # a benchmark test in a build without benchmarks
  endif()
  target_compile_definitions(app_${stem} PRIVATE LFCVR_EXE="$<TARGET_FILE:lfcvr>")
  add_dependencies(app_${stem} lfcvr)
endforeach()
