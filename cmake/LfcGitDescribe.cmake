# Writes OUT (a header defining LFC_GIT_DESCRIBE) from `git describe` of SOURCE_DIR, run at
# every build (app/CMakeLists.txt), and rewrites it only when the text changes, so that an
# unchanged commit recompiles nothing. Outside a git checkout the commit is "unknown".
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE describe OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE result)
if(NOT result EQUAL 0 OR NOT describe)
  set(describe "unknown")
endif()
set(text "// Generated at build time by cmake/LfcGitDescribe.cmake.\n#define LFC_GIT_DESCRIBE \"${describe}\"\n")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT "${old}" STREQUAL "${text}")
  file(WRITE ${OUT} "${text}")
endif()
