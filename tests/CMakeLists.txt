# One GoogleTest executable per module (`TEST(Module, Behaviour)`), discovered by ctest.
lfc_add_test(core_volume_test SOURCES core/volume_test.cpp LIBS lfc_core)
lfc_add_test(core_view_test SOURCES core/view_test.cpp LIBS lfc_core)
if(LFC_WITH_IO)
  lfc_add_test(io_image_io_test SOURCES io/image_io_test.cpp LIBS lfc_io)
endif()
