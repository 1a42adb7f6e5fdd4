# Sources of lfc_core/trace (added to lfc_core with target_sources).
