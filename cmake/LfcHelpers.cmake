# Shared compile settings and helpers for lfcvr targets.

# lfc_target_defaults(target): warnings, include root, sanitizers.
function(lfc_target_defaults target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter>)
  if(LFC_SANITIZE)
    target_compile_options(${target} PRIVATE
      $<$<COMPILE_LANGUAGE:CXX>:-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined>)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# lfc_add_test(NAME SOURCES src... LIBS lib... [LABELS l...] [XVFB])
# One GoogleTest executable per module; tests are discovered so each TEST is a ctest case.
function(lfc_add_test name)
  cmake_parse_arguments(T "XVFB" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  lfc_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    LFC_SHARED_DATA_DIR="${LFC_SHARED_DATA_DIR}"
    LFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set(props LABELS "${T_LABELS}")
  if(T_XVFB)
    # Rendering tests run under the Xvfb that tests/run_xvfb.sh starts for the whole run.
    list(APPEND props RESOURCE_LOCK xvfb)
  endif()
  gtest_discover_tests(${name} PROPERTIES ${props} DISCOVERY_TIMEOUT 60)
endfunction()
