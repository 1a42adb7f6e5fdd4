# lfc_write_link_lines(FILE): writes, at generate time, one line per library and program
# target of the project (tests excluded) -- "target<TAB>source folder<TAB>linked libraries"
# -- for tests/arch/check_architecture.py, which checks them against README "Architecture".
function(lfc_collect_targets dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub ${subdirs})
    lfc_collect_targets(${sub} sub_targets)
    list(APPEND targets ${sub_targets})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

function(lfc_write_link_lines file)
  lfc_collect_targets(${PROJECT_SOURCE_DIR} targets)
  set(content "")
  foreach(t ${targets})
    get_target_property(type ${t} TYPE)
    get_target_property(dir ${t} SOURCE_DIR)
    file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${dir})
    if(NOT type MATCHES "^(STATIC_LIBRARY|SHARED_LIBRARY|EXECUTABLE|OBJECT_LIBRARY)$" OR
       rel MATCHES "^(tests|_googletest)(/|$)" OR rel MATCHES "^\\.\\.")
      continue()
    endif()
    string(APPEND content "${t}\t${rel}\t$<JOIN:$<TARGET_PROPERTY:${t},LINK_LIBRARIES>,;>\n")
  endforeach()
  file(GENERATE OUTPUT ${file} CONTENT "${content}")
endfunction()
