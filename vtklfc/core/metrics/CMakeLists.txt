# Sources of lfc_core/metrics (added to lfc_core with target_sources).
target_sources(lfc_core PRIVATE ssim.cpp)
# The SSIM window sums vectorize only at -O3 (GCC 12's -O2 cost model refuses the runtime
# alias checks): about twice the frame rate of -O2 at 1280x720.
set_source_files_properties(ssim.cpp TARGET_DIRECTORY lfc_core PROPERTIES
  COMPILE_OPTIONS "$<$<CONFIG:Release,RelWithDebInfo,MinSizeRel>:-O3>")
