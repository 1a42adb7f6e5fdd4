# cmake -DBINARY=path -P check_no_qt.cmake: fails if the program's dynamic dependencies
# (ldd) include Qt or VTK's Qt widget module. The CLI and the tests link no Qt; only the
# viewer target may (README "Architecture").
execute_process(COMMAND ldd ${BINARY} OUTPUT_VARIABLE deps ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ldd ${BINARY} failed (${rc}): ${err}")
endif()
string(REGEX MATCHALL "[^\n]*(libQt|GUISupportQt)[^\n]*" qt "${deps}")
if(qt)
  message(FATAL_ERROR "${BINARY} links Qt:\n${qt}")
endif()
string(REGEX MATCHALL "\n" lines "${deps}")
list(LENGTH lines n)
message(STATUS "${BINARY}: ${n} shared libraries, none of them Qt")
