lfc_add_tests_in_folder(core LIBS lfc_core
  BENCH_TESTS cache_bench_test cache_bench_light_field_test cache_probability_test
              cache_strategy_test)
