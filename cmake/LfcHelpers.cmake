# Shared compile settings and helpers for lfcvr targets.

# lfc_target_defaults(target): warnings, include root, sanitizers.
function(lfc_target_defaults target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter>)
  # No silent a * b + c fusion: GCC fuses by default wherever the ISA has FMA, which the
  # x86-64-v3 clones (cpu_dispatch.h) do, so results would depend on the CPU and drift from
  # CUDA's exact kernel (--fmad=false). Explicit std::fma stays fused.
  target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)
  if(LFC_SANITIZE)
    target_compile_options(${target} PRIVATE
      $<$<COMPILE_LANGUAGE:CXX>:-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined>)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# lfc_add_test(NAME SOURCES src... LIBS lib... LABELS area [XVFB])
# One GoogleTest executable per module; tests are discovered so each TEST is a ctest case.
function(lfc_add_test name)
  cmake_parse_arguments(T "XVFB;SERIAL" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  lfc_target_defaults(${name})
  # Test code itself (assertions, fixtures, small references) compiles at -O1 with line
  # tables only: the test objects were half the build's core-seconds at -O2 -g and take
  # about half as long this way (a fresh build: 1223 instead of 1773 core-seconds); the
  # code under test is in the libraries, built as configured.
  target_compile_options(${name} PRIVATE
    $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CONFIG:RelWithDebInfo,Release>>:-O1 -g1>)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    LFC_SHARED_DATA_DIR="${LFC_SHARED_DATA_DIR}"
    LFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # One label per test, its area (core, io, app, vtk, cuda): gtest_discover_tests passes
  # PROPERTIES on as name/value pairs, so a list of labels would keep only its first entry.
  # Select groups with a regex instead: `ctest -L '^(core|io)$'`.
  list(GET T_LABELS 0 label)
  # SERIAL: the test's cases run alone (ctest -j runs nothing beside them).
  set(serial "")
  if(T_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} ${serial} DISCOVERY_TIMEOUT 60)
endfunction()

# lfc_add_tests_in_folder(AREA LIBS lib... [EXTRA_SOURCES src...] [BENCH_TESTS stem...] [XVFB] [SERIAL]):
# one test executable per *_test.cpp in the calling folder, so that adding a module's test
# needs no CMake edit. The BENCH_TESTS (file stems) use the benchmark light fields as
# fixtures: they also link lfc_bench and are left out when it is not built
# (LFC_BUILD_BENCHMARKS=OFF).
function(lfc_add_tests_in_folder area)
  cmake_parse_arguments(T "XVFB;SERIAL" "" "LIBS;EXTRA_SOURCES;BENCH_TESTS" ${ARGN})
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
  # Tests of benchmark code and of the `lfcvr bench` commands (*bench*_test.cpp) are built
  # only with the benchmarks.
  if(NOT LFC_BUILD_BENCHMARKS)
    list(FILTER test_sources EXCLUDE REGEX "/[^/]*bench[^/]*_test\\.cpp$")
  endif()
  foreach(src ${test_sources})
    get_filename_component(stem ${src} NAME_WE)
    set(xvfb_flag "")
    if(T_XVFB)
      set(xvfb_flag XVFB)
    endif()
    set(libs ${T_LIBS})
    if(stem IN_LIST T_BENCH_TESTS)
      if(NOT TARGET lfc_bench)
        continue()
      endif()
      list(APPEND libs lfc_bench)
    endif()
    set(serial_flag "")
    if(T_SERIAL)
      set(serial_flag SERIAL)
    endif()
    lfc_add_test(${area}_${stem} SOURCES ${src} ${T_EXTRA_SOURCES} LIBS ${libs}
                 LABELS ${area} ${xvfb_flag} ${serial_flag})
  endforeach()
endfunction()
