lfc_add_tests_in_folder(core LIBS lfc_core)
