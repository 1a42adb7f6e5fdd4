lfc_add_tests_in_folder(io LIBS lfc_io lfc_json LABELS sanitize)
