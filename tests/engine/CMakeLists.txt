lfc_add_tests_in_folder(engine LIBS lfc_engine)
