# Runs sfftrace on one malformed scene and checks that it is rejected properly.
#
#   cmake -DSFFTRACE=<binary> -DCASE_DIR=<dir> -DNAME=<name> [-DSCENE=<file>] -DOPTIONS=<options>
#         -DEXPECT=<substring> [-DWORK_DIR=<dir>] -P run_bad_case.cmake
#
# The binary runs in CASE_DIR as `sfftrace OPTIONS SCENE WORK_DIR/out.ppm`, so the file name
# in its message is the relative SCENE (default NAME.sff; NAME.nff for an NFF case). OPTIONS is one string of space-separated rtrace words
# (e.g. "w64 h64 t2"). WORK_DIR (default: a new directory under the temporary directory) is
# emptied first. The case passes when
#   - the program ends by itself within 20 s with a non-zero exit code that is not a signal,
#   - its stderr contains EXPECT (which may hold spaces, quotes, parentheses and semicolons;
#     the sequence @SEMICOLON@ in EXPECT stands for ';', for callers that cannot pass one),
#   - WORK_DIR is empty afterwards (no image, no temporary file), and
#   - CASE_DIR holds the same files as before.

foreach(var SFFTRACE CASE_DIR NAME)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "run_bad_case.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT DEFINED EXPECT OR "${EXPECT}" STREQUAL "")
  message(FATAL_ERROR "run_bad_case.cmake: -DEXPECT=... is required (and must not be empty)")
endif()
if(NOT DEFINED SCENE OR "${SCENE}" STREQUAL "")
  set(SCENE "${NAME}.sff")
endif()
if(NOT EXISTS "${CASE_DIR}/${SCENE}")
  message(FATAL_ERROR "bad.${NAME}: scene ${CASE_DIR}/${SCENE} does not exist")
endif()

string(REPLACE "@SEMICOLON@" ";" expect "${EXPECT}")
separate_arguments(options UNIX_COMMAND "${OPTIONS}")

if(NOT DEFINED WORK_DIR OR "${WORK_DIR}" STREQUAL "")
  if(DEFINED ENV{TMPDIR} AND IS_DIRECTORY "$ENV{TMPDIR}")
    set(tmp_root "$ENV{TMPDIR}")
  else()
    set(tmp_root "/tmp")
  endif()
  string(RANDOM LENGTH 12 suffix)
  set(WORK_DIR "${tmp_root}/sfftrace-bad-${NAME}-${suffix}")
endif()
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
set(output "${WORK_DIR}/out.ppm")

# Every entry of a directory, hidden ones included.
function(list_dir dir out_var)
  file(GLOB entries LIST_DIRECTORIES true "${dir}/*" "${dir}/.*")
  list(REMOVE_DUPLICATES entries)
  list(SORT entries)
  set(${out_var} "${entries}" PARENT_SCOPE)
endfunction()

list_dir("${CASE_DIR}" case_dir_before)

execute_process(
  COMMAND "${SFFTRACE}" ${options} "${SCENE}" "${output}"
  WORKING_DIRECTORY "${CASE_DIR}"
  TIMEOUT 20
  RESULT_VARIABLE rc
  OUTPUT_VARIABLE out
  ERROR_VARIABLE err)

string(JOIN " " shown_options ${options})
set(context "bad.${NAME}: `sfftrace ${shown_options} ${SCENE} ${output}` in ${CASE_DIR}
  exit: ${rc}
  stderr: ${err}
  stdout: ${out}
  expected stderr to contain: ${expect}")

# RESULT_VARIABLE is a number for a normal exit, and a text ("Segmentation fault",
# "Process terminated due to timeout", ...) for a signal or a timeout.
if(NOT rc MATCHES "^[0-9]+$")
  message(FATAL_ERROR "${context}\n=> the program crashed or hung (${rc})")
endif()
if(rc EQUAL 0)
  message(FATAL_ERROR "${context}\n=> the program accepted a malformed scene (exit code 0)")
endif()
if(rc GREATER_EQUAL 128)
  message(FATAL_ERROR "${context}\n=> exit code ${rc} looks like a signal, not an error exit")
endif()

string(FIND "${err}" "${expect}" found)
if(found EQUAL -1)
  message(FATAL_ERROR "${context}\n=> stderr does not contain the expected message")
endif()

list_dir("${WORK_DIR}" left)
if(left)
  string(REPLACE ";" "\n    " left "${left}")
  message(FATAL_ERROR "${context}\n=> files were left behind:\n    ${left}")
endif()

list_dir("${CASE_DIR}" case_dir_after)
if(NOT case_dir_before STREQUAL case_dir_after)
  set(added "${case_dir_after}")
  if(case_dir_before)
    list(REMOVE_ITEM added ${case_dir_before})
  endif()
  string(REPLACE ";" "\n    " added "${added}")
  message(FATAL_ERROR "${context}\n=> the case directory changed; new entries:\n    ${added}")
endif()

file(REMOVE_RECURSE "${WORK_DIR}")
