# lfc_cuda: device page cache, light-field render, compositor and SSIM kernels. Shares its
# per-pixel maths with lfc_core through LFC_HOST_DEVICE headers. Optional.
add_library(lfc_cuda
  device.cu
)
target_include_directories(lfc_cuda PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfc_cuda PUBLIC lfc_core)
# GLM's defaulted constructors carry __host__ __device__, which nvcc warns about (20012).
target_compile_options(lfc_cuda PRIVATE
  $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -Xcudafe=--diag_suppress=20012 -lineinfo>)
set_target_properties(lfc_cuda PROPERTIES CUDA_SEPARABLE_COMPILATION OFF)
