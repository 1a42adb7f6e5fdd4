# libFuzzer target for the z-stack reader (clang only): -DLFC_BUILD_FUZZERS=ON adds coverage
# instrumentation to lfc_core and lfc_io and builds zstack_fuzzer. See README.md.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "LFC_BUILD_FUZZERS needs clang (CC=clang CXX=clang++)")
endif()
foreach(lib lfc_core lfc_io)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()
add_executable(zstack_fuzzer zstack_fuzzer.cpp)
lfc_target_defaults(zstack_fuzzer)
target_compile_options(zstack_fuzzer PRIVATE -fsanitize=fuzzer)
target_link_options(zstack_fuzzer PRIVATE -fsanitize=fuzzer)
target_link_libraries(zstack_fuzzer PRIVATE lfc_io)
