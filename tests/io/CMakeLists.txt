lfc_add_tests_in_folder(io LIBS lfc_io LABELS sanitize)
