# The lfcvr command line (and, with Qt, the viewer). Each subcommand lives in its own
# file under cli/ and registers itself from main.cpp.
find_package(CLI11 REQUIRED)

set(LFCVR_SOURCES cli/main.cpp)
set(LFCVR_LIBS lfc_core CLI11::CLI11)
set(LFCVR_DEFS "")
if(LFC_WITH_IO)
  list(APPEND LFCVR_LIBS lfc_io)
  list(APPEND LFCVR_DEFS LFC_HAVE_IO=1)
endif()
if(LFC_WITH_VTK)
  list(APPEND LFCVR_LIBS vtklfc)
  list(APPEND LFCVR_DEFS LFC_HAVE_VTK=1)
endif()
if(LFC_HAVE_CUDA)
  list(APPEND LFCVR_DEFS LFC_HAVE_CUDA=1)
endif()

add_executable(lfcvr ${LFCVR_SOURCES})
target_link_libraries(lfcvr PRIVATE ${LFCVR_LIBS})
target_compile_definitions(lfcvr PRIVATE ${LFCVR_DEFS})
lfc_target_defaults(lfcvr)
