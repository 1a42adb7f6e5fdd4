# lfc_io: z-stack reader (libtiff), page store, image/CSV/JSON writers. Depends on lfc_core.
add_library(lfc_io
  batch_math.cpp
  image_io.cpp
  zstack_metadata.cpp
  zstack_reader.cpp
  zstack_reader_probe.cpp
  zstack_sample.cpp
  zstack_tiff.cpp
  zstack_tiff_decode.cpp
  zstack_tiff_format.cpp
  zstack_writer.cpp
)
target_include_directories(lfc_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfc_io PUBLIC lfc_core PRIVATE TIFF::TIFF PNG::PNG Threads::Threads)
lfc_target_defaults(lfc_io)
# glibc's vector maths (AVX2 exp, log, sin, cos, erf) for the sample generator's noise and
# profiles; without it batch_math.cpp falls back to libm.
find_library(LFC_LIBMVEC mvec)
if(LFC_LIBMVEC AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_definitions(lfc_io PRIVATE LFC_HAVE_LIBMVEC)
  target_link_libraries(lfc_io PRIVATE mvec)  # glibc's, a system library like m
endif()
# Report writers: SVG charts (text, no VTK or X), HTML pages and CSV tables.
target_sources(lfc_io PRIVATE svg_chart.cpp html_page.cpp csv.cpp)
# The on-disk light field (manifest JSON + page and fallback files).
target_sources(lfc_io PRIVATE lightfield_store.cpp)
target_link_libraries(lfc_io PRIVATE lfc_json)

if(LFC_BUILD_BENCHMARKS)
  # Whole-stack read time and memory against other readers (docs/io.md).
  add_executable(lfc_bench_zstack_read bench_zstack_read.cpp)
  target_link_libraries(lfc_bench_zstack_read PRIVATE lfc_io)
  lfc_target_defaults(lfc_bench_zstack_read)
endif()
