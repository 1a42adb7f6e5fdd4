# Sources of lfc_core/cache (added to lfc_core with target_sources).
