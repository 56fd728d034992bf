# Malformed scenes: one CTest test `bad.<name>` per row of cases.tsv. Each row is
#   name <TAB> rtrace option words <TAB> expected stderr substring
# and run_bad_case.cmake checks that sfftrace rejects tests/bad/<name>.sff (or <name>.nff) with
# that message, a non-zero exit code and no image left behind. Lines starting with '#' are
# comments.

set(bad_cases_file "${CMAKE_CURRENT_SOURCE_DIR}/cases.tsv")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${bad_cases_file}")

# file(STRINGS) returns a list, so a ';' inside a line would split it. Hide them first.
file(READ "${bad_cases_file}" bad_cases_text)
string(REPLACE ";" "@SEMICOLON@" bad_cases_text "${bad_cases_text}")
string(REPLACE "\r" "" bad_cases_text "${bad_cases_text}")
string(REPLACE "\n" ";" bad_case_lines "${bad_cases_text}")

set(bad_case_count 0)
foreach(line IN LISTS bad_case_lines)
  if(line STREQUAL "" OR line MATCHES "^#")
    continue()
  endif()
  string(FIND "${line}" "\t" tab1)
  if(tab1 LESS 1)
    message(FATAL_ERROR "${bad_cases_file}: bad row (expected name<TAB>options<TAB>expected): ${line}")
  endif()
  string(SUBSTRING "${line}" 0 ${tab1} name)
  math(EXPR rest_start "${tab1} + 1")
  string(SUBSTRING "${line}" ${rest_start} -1 rest)
  string(FIND "${rest}" "\t" tab2)
  if(tab2 LESS 0)
    message(FATAL_ERROR "${bad_cases_file}: bad row (expected name<TAB>options<TAB>expected): ${line}")
  endif()
  string(SUBSTRING "${rest}" 0 ${tab2} options)
  math(EXPR expect_start "${tab2} + 1")
  string(SUBSTRING "${rest}" ${expect_start} -1 expect)
  if(expect STREQUAL "")
    message(FATAL_ERROR "${bad_cases_file}: case ${name} has no expected message")
  endif()
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${name}.sff")
    set(scene "${name}.sff")
  elseif(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${name}.nff")
    set(scene "${name}.nff")
  else()
    message(FATAL_ERROR "${bad_cases_file}: case ${name}: neither ${name}.sff nor ${name}.nff exists")
  endif()

  add_test(NAME bad.${name}
    COMMAND ${CMAKE_COMMAND}
      "-DSFFTRACE=$<TARGET_FILE:sfftrace>"
      "-DCASE_DIR=${CMAKE_CURRENT_SOURCE_DIR}"
      "-DNAME=${name}"
      "-DSCENE=${scene}"
      "-DOPTIONS=${options}"
      "-DEXPECT=${expect}"
      "-DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work/${name}"
      -P "${CMAKE_CURRENT_SOURCE_DIR}/run_bad_case.cmake")
  set_tests_properties(bad.${name} PROPERTIES LABELS "bad" TIMEOUT 60)
  math(EXPR bad_case_count "${bad_case_count} + 1")
endforeach()

if(bad_case_count EQUAL 0)
  message(FATAL_ERROR "${bad_cases_file}: no cases")
endif()
