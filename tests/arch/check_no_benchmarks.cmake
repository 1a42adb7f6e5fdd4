# cmake -DSOURCE_DIR=... -DBUILD_DIR=... -DGENERATOR=... -DOPTIONS=a;b [-DPENDING=f,g]
#       -P check_no_benchmarks.cmake
# Configures the tree with -DLFC_BUILD_BENCHMARKS=OFF (and the parent build's component
# options) in BUILD_DIR and fails if any file it would compile is benchmark code: a file
# under bench/, or one whose name says bench (the `lfcvr bench` commands, benchmark tests).
# Configure only: compile_commands.json lists every translation unit the build would compile.
cmake_minimum_required(VERSION 3.22)  # IN_LIST
string(REPLACE "," ";" PENDING "${PENDING}")
file(REMOVE_RECURSE ${BUILD_DIR})
execute_process(
  COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${BUILD_DIR} -G ${GENERATOR}
          -DLFC_BUILD_BENCHMARKS=OFF -DCMAKE_EXPORT_COMPILE_COMMANDS=ON ${OPTIONS}
  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring without benchmarks failed (${rc}):\n${out}\n${err}")
endif()
file(READ ${BUILD_DIR}/compile_commands.json commands)
string(REGEX MATCHALL "\"file\": \"[^\"]*\"" files "${commands}")
set(compiled 0)
set(bench "")
set(pending_seen "")
foreach(entry ${files})
  string(REGEX REPLACE "^\"file\": \"(.*)\"$" "\\1" path "${entry}")
  file(RELATIVE_PATH rel ${SOURCE_DIR} ${path})
  if(rel MATCHES "^\\.\\.")
    continue()  # third-party sources (GoogleTest built from source)
  endif()
  math(EXPR compiled "${compiled} + 1")
  get_filename_component(name ${rel} NAME)
  if(rel MATCHES "^bench/" OR name MATCHES "bench")
    if(rel IN_LIST PENDING)
      list(APPEND pending_seen ${rel})
    else()
      list(APPEND bench ${rel})
    endif()
  endif()
endforeach()
file(REMOVE_RECURSE ${BUILD_DIR})
if(compiled EQUAL 0)
  message(FATAL_ERROR "compile_commands.json lists no project source: nothing was checked")
endif()
if(bench)
  list(JOIN bench "\n  " bench)
  message(FATAL_ERROR "a build without benchmarks compiles benchmark code:\n  ${bench}")
endif()
foreach(p ${PENDING})
  if(NOT p IN_LIST pending_seen)
    message(FATAL_ERROR "${p} is listed as a pending benchmark move (tests/arch/CMakeLists.txt) "
                        "but is no longer compiled without benchmarks: remove it from the list")
  endif()
  message(WARNING "pending benchmark move: ${p} is still compiled without benchmarks")
endforeach()
message(STATUS "without benchmarks: ${compiled} translation units, none of them benchmark code")
