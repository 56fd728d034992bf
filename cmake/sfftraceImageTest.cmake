# sfftrace_add_image_test: a CTest test that renders a scene with sfftrace and compares the
# picture with a reference image (sfftrace diff, idiff's thresholds). Included by
# sfftraceConfig.cmake; needs the imported target sfftrace::sfftrace.
#
#   sfftrace_add_image_test(NAME name SCENE scene REFERENCE image
#       [OPTIONS word...]         # render options: long options or rtrace words
#       [FAIL a] [FAIL_PERCENT p] [HARD_FAIL h] [WARN a] [WARN_PERCENT p]
#       [BLUR n] [MASK image] [ALTERNATES image...]
#       [LABELS label...] [TIMEOUT seconds])
#
# Relative paths are taken from CMAKE_CURRENT_SOURCE_DIR. The picture is rendered in the
# reference's format (by its extension), in the scene's folder (scenes name their data files
# relative to it). Defaults: FAIL 0.02, FAIL_PERCENT 0.5 (a pixel fails when a channel differs
# by more than 0.02; the test when more than 0.5 % of the pixels fail), WARN as FAIL; HARD_FAIL,
# WARN_PERCENT, BLUR as sfftrace diff's defaults. With ALTERNATES the test passes when any of the
# images matches, and says which one did (or which one came closest).
#
# Everything the test makes goes to ${CMAKE_CURRENT_BINARY_DIR}/sfftrace-images/<name>/: the
# rendered image, a copy of the reference it was compared with, PNG copies of both for
# browsers and CDash, the difference image and result.json; `sfftrace report` collects them.
# SFFTRACE_TEST_UPDATE=1 in the environment of ctest rewrites the reference of a failing test
# (and creates a missing one) from the image just rendered; such a test fails, naming the file
# it wrote, and passes when run again. A reference is never written where the image or the
# mask could not be read or sfftrace diff failed.

set(_SFFTRACE_RUN_IMAGE_TEST "${CMAKE_CURRENT_LIST_DIR}/sfftraceRunImageTest.cmake")

function(sfftrace_add_image_test)
  cmake_parse_arguments(PARSE_ARGV 0 arg ""
    "NAME;SCENE;REFERENCE;FAIL;FAIL_PERCENT;HARD_FAIL;WARN;WARN_PERCENT;BLUR;MASK;TIMEOUT"
    "OPTIONS;ALTERNATES;LABELS")
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "sfftrace_add_image_test: unknown arguments: ${arg_UNPARSED_ARGUMENTS}")
  endif()
  foreach(required NAME SCENE REFERENCE)
    if(NOT arg_${required})
      message(FATAL_ERROR "sfftrace_add_image_test(${arg_NAME}): ${required} is required")
    endif()
  endforeach()
  if(NOT arg_NAME MATCHES "^[A-Za-z0-9_.+-]+$" OR arg_NAME MATCHES "^\\.")
    message(FATAL_ERROR "sfftrace_add_image_test(${arg_NAME}): a NAME is made of letters, "
                        "digits and _ . + - (it names the test's folder)")
  endif()
  if(NOT TARGET sfftrace::sfftrace)
    message(FATAL_ERROR "sfftrace_add_image_test: no target sfftrace::sfftrace; "
                        "use find_package(sfftrace) first")
  endif()
  foreach(threshold FAIL FAIL_PERCENT HARD_FAIL WARN WARN_PERCENT BLUR TIMEOUT)
    if(DEFINED arg_${threshold} AND NOT arg_${threshold} MATCHES "^[0-9]*\\.?[0-9]+([eE][-+]?[0-9]+)?$")
      message(FATAL_ERROR "sfftrace_add_image_test(${arg_NAME}): ${threshold} "
                          "'${arg_${threshold}}' is not a number of 0 or more")
    endif()
  endforeach()
  if(NOT DEFINED arg_FAIL)
    set(arg_FAIL 0.02)
  endif()
  if(NOT DEFINED arg_FAIL_PERCENT)
    set(arg_FAIL_PERCENT 0.5)
  endif()
  if(NOT DEFINED arg_WARN)
    set(arg_WARN ${arg_FAIL})
  endif()

  set(diff_options --fail ${arg_FAIL} --failpercent ${arg_FAIL_PERCENT} --warn ${arg_WARN})
  if(DEFINED arg_HARD_FAIL)
    list(APPEND diff_options --hardfail ${arg_HARD_FAIL})
  endif()
  if(DEFINED arg_WARN_PERCENT)
    list(APPEND diff_options --warnpercent ${arg_WARN_PERCENT})
  endif()
  if(DEFINED arg_BLUR)
    list(APPEND diff_options --blur ${arg_BLUR})
  endif()
  set(mask "")
  if(arg_MASK)
    get_filename_component(mask "${arg_MASK}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    list(APPEND diff_options --mask ${mask})
  endif()

  get_filename_component(scene "${arg_SCENE}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  set(references "")
  foreach(reference IN LISTS arg_REFERENCE arg_ALTERNATES)
    get_filename_component(reference "${reference}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    list(APPEND references "${reference}")
  endforeach()
  set(images "${CMAKE_CURRENT_BINARY_DIR}/sfftrace-images")
  set(out "${images}/${arg_NAME}")

  # The test's settings, read by the script at test time (a file, so that lists and odd
  # characters need no escaping on a command line).
  set(settings "${images}/${arg_NAME}.cmake")
  set(content "")
  foreach(var IN ITEMS NAME:arg_NAME SCENE:scene REFERENCES:references MASK:mask OUT:out
                       OPTIONS:arg_OPTIONS DIFF_OPTIONS:diff_options)
    string(REPLACE ":" ";" pair "${var}")
    list(GET pair 0 key)
    list(GET pair 1 value)
    string(APPEND content "set(${key} [==[${${value}}]==])\n")
  endforeach()
  file(WRITE "${settings}" "${content}")

  add_test(NAME "${arg_NAME}"
    COMMAND "${CMAKE_COMMAND}" "-DSFFTRACE=$<TARGET_FILE:sfftrace::sfftrace>"
            "-DSETTINGS=${settings}" -P "${_SFFTRACE_RUN_IMAGE_TEST}")
  set_property(TEST "${arg_NAME}" PROPERTY ATTACHED_FILES_ON_FAIL
    "${out}/rendered.png" "${out}/reference.png" "${out}/difference.png")
  if(arg_LABELS)
    set_property(TEST "${arg_NAME}" PROPERTY LABELS ${arg_LABELS})
  endif()
  if(DEFINED arg_TIMEOUT)
    set_property(TEST "${arg_NAME}" PROPERTY TIMEOUT ${arg_TIMEOUT})
  endif()
endfunction()
