# libtiff is linked for tests that write layouts and codecs with it (zstack_codec_test).
lfc_add_tests_in_folder(io LIBS lfc_io lfc_json TIFF::TIFF BENCH_TESTS cache_bench_store_test)
