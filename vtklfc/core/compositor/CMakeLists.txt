# Sources of lfc_core/compositor (added to lfc_core with target_sources). The per-pixel
# choice is header-only (compositor.h) and shared with the CUDA kernel.
target_sources(lfc_core PRIVATE compositor_cpu.cpp)
