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
