# lfc_bench: benchmark-only code, kept out of the product libraries (lfc_core): the strategy
# benchmark (run_strategy_bench, its meters and outputs), the pixel-free benchmark light
# fields (product geometry, closed-form model) and the page-query benchmark program.
# Built with LFC_BUILD_BENCHMARKS; the tests that use these light fields as fixtures link it.
add_library(lfc_bench
  bench_light_field.cpp
  spec_items.cpp
  strategy_bench.cpp
  synthetic_light_field.cpp
)
target_link_libraries(lfc_bench PUBLIC lfc_core PRIVATE lfc_json)
lfc_target_defaults(lfc_bench)

# Per-call page testing cost and tightness along a trace (see the file comment).
add_executable(lfc_bench_page_query bench_page_query.cpp)
target_link_libraries(lfc_bench_page_query PRIVATE lfc_bench)
lfc_target_defaults(lfc_bench_page_query)
