# Sources of lfc_core/cache (added to lfc_core with target_sources). The strategy
# benchmark and its light fields live in bench/cache (lfc_bench, LFC_BUILD_BENCHMARKS).
target_sources(lfc_core PRIVATE
  budget.cpp
  cpu_slot_pool.cpp
  dead_reckoning.cpp
  forecast_worker.cpp
  frame_driver.cpp
  page_cache.cpp
  strategy_lru.cpp
  strategy_on_demand.cpp
  strategy_probability.cpp
  strategy_registry.cpp
  upload_cost.cpp
)
