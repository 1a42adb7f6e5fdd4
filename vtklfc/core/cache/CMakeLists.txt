# Sources of lfc_core/cache (added to lfc_core with target_sources).
target_sources(lfc_core PRIVATE
  budget.cpp
  cpu_slot_pool.cpp
  dead_reckoning.cpp
  frame_driver.cpp
  page_cache.cpp
  bench_light_field.cpp
  strategy_bench.cpp
  strategy_lru.cpp
  strategy_on_demand.cpp
  strategy_probability.cpp
  strategy_registry.cpp
  synthetic_light_field.cpp
)

if(LFC_BUILD_BENCHMARKS)
  # Per-call page testing cost and tightness along a trace (see the file comment).
  add_executable(lfc_bench_page_query bench_page_query.cpp)
  target_link_libraries(lfc_bench_page_query PRIVATE lfc_core)
  lfc_target_defaults(lfc_bench_page_query)
endif()
