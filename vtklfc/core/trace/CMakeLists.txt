# Sources of lfc_core/trace (added to lfc_core with target_sources).
target_sources(lfc_core PRIVATE trace.cpp trace_json.cpp trace_generate.cpp)
