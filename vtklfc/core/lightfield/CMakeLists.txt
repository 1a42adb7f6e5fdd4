# Sources of lfc_core/lightfield (added to lfc_core with target_sources).
target_sources(lfc_core PRIVATE page_layout.cpp)
