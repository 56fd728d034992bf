# Two suites of generated scenes, each a Python script that lists its cases (`--list`) and runs
# one (`--bin sfftrace --case NAME`): one CTest test `<prefix>.<case>` per case, labelled
# `stress`; the timeout catches a hang.
#   stress.py   (stress.*)   the renderer's arithmetic: far from the origin, tiny and huge
#                            objects, grazing rays, coincident CSG faces, degenerate polygons,
#                            each rendered with --check-finite and checked for a property.
#   extremes.py (extremes.*) the edges of the input: CSG nested to the limit and past it, a ray
#                            tree 256 deep, blocks of 10^5 elements, tokens of 10^6 characters,
#                            hostile frame names, outputs that cannot be written, endless and
#                            binary input, Ctrl-C; exit codes, messages, the files left and
#                            generous time bounds.
find_program(PYTHON3 python3 REQUIRED)

function(sfftrace_add_case_suite prefix script timeout)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${script}")
  execute_process(COMMAND ${PYTHON3} ${script} --list OUTPUT_VARIABLE cases RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${script} --list failed (${rc})")
  endif()
  string(STRIP "${cases}" cases)
  string(REPLACE "\n" ";" cases "${cases}")
  foreach(name IN LISTS cases)
    add_test(NAME ${prefix}.${name}
      COMMAND ${PYTHON3} ${script} --bin $<TARGET_FILE:sfftrace> --case ${name})
    set_tests_properties(${prefix}.${name} PROPERTIES LABELS "stress" TIMEOUT ${timeout})
  endforeach()
endfunction()

sfftrace_add_case_suite(stress "${CMAKE_CURRENT_SOURCE_DIR}/stress.py" 300)
sfftrace_add_case_suite(extremes "${CMAKE_CURRENT_SOURCE_DIR}/extremes.py" 120)
