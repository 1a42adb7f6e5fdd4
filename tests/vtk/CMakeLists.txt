lfc_add_tests_in_folder(vtk LIBS vtklfc lfc_io XVFB)
