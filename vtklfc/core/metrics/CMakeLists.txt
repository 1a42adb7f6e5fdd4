# Sources of lfc_core/metrics (added to lfc_core with target_sources).
