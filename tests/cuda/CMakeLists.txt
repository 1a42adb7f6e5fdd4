lfc_add_tests_in_folder(cuda LIBS lfc_cuda lfc_engine)
