# Reference-image conformance: every row of the ../shared/reference manifests is a test of its
# own, registered with sfftrace_add_image_test from this build tree's CMake package, found as a
# user's project finds it (sfftrace_DIR=<build>): rendered through rtrace's own option words (with --check-finite:
# a NaN or infinite pixel fails the picture) and compared with the reference by sfftrace diff,
# fail 0.02, failpercent 0.5. Without ../shared beside the checkout one test per manifest
# reports SKIPPED (exit 77).
set(SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The shared folder with reference pictures")
find_program(PYTHON3 python3 REQUIRED)
find_package(sfftrace ${PROJECT_VERSION} EXACT CONFIG REQUIRED PATHS ${PROJECT_BINARY_DIR}
             NO_DEFAULT_PATH)

# add_reference_pictures(NAME MANIFEST ONLY [SKIP regex] [SCENE_EXT .ext] [SCENE_COLUMN col]):
# a test ref.NAME.PICTURE for each row of MANIFEST (relative to SHARED_DIR) whose picture
# matches the regex ONLY and not SKIP; SCENE_EXT renders the scene of that extension beside the
# manifest's (.nff beside .sff), SCENE_COLUMN names the column with the scene (scn).
function(add_reference_pictures name manifest only)
  cmake_parse_arguments(PARSE_ARGV 3 arg "" "SKIP;SCENE_EXT;SCENE_COLUMN" "")
  if(NOT arg_SKIP)
    set(arg_SKIP "^$")
  endif()
  if(NOT arg_SCENE_COLUMN)
    set(arg_SCENE_COLUMN scene)
  endif()
  set(path "${SHARED_DIR}/${manifest}")
  if(NOT EXISTS "${path}")
    add_test(NAME ref.${name}
      COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/refcheck_or_skip.py
              --shared ${SHARED_DIR} --bin $<TARGET_FILE:sfftrace> --manifest ${manifest} --only .)
    set_tests_properties(ref.${name} PROPERTIES SKIP_RETURN_CODE 77)
    return()
  endif()
  get_filename_component(folder "${path}" DIRECTORY)
  file(STRINGS "${path}" rows)
  list(POP_FRONT rows header)
  string(REPLACE "\t" ";" header "${header}")
  list(FIND header png png_column)
  list(FIND header options options_column)
  list(FIND header ${arg_SCENE_COLUMN} scene_column)
  foreach(row IN LISTS rows)
    string(REPLACE "\t" ";" fields "${row}")
    list(GET fields ${png_column} png)
    if(png STREQUAL "-" OR NOT png MATCHES "${only}" OR png MATCHES "${arg_SKIP}")
      continue()
    endif()
    list(GET fields ${scene_column} scene)
    list(GET fields ${options_column} words)
    separate_arguments(words UNIX_COMMAND "${words}")
    if(arg_SCENE_EXT)
      string(REGEX REPLACE "\\.[^./]*$" "${arg_SCENE_EXT}" scene "${scene}")
    endif()
    get_filename_component(picture "${png}" NAME_WLE)
    sfftrace_add_image_test(NAME ref.${name}.${picture}
      SCENE "${SHARED_DIR}/${scene}" REFERENCE "${folder}/${png}"
      OPTIONS ${words} --check-finite
      LABELS reference TIMEOUT 300)
  endforeach()
endfunction()

add_reference_pictures(main reference/MANIFEST.tsv ".")
# Pictures with random samples (jitter, depth of field) are compared statistically below; the
# B and R outputs by outputs_check.py (the manifest would write them beside the read-only scenes).
add_reference_pictures(features reference/features/MANIFEST.tsv "."
  SKIP "^feat_(opt_base_(j1|p2_j1|P|d1|p2_BR)|opt_ambient_d)")
# Random samples (jitter, depth of field, distributed ambient rays): compared statistically.
add_test(NAME ref.features_stochastic
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/stochastic_check.py
          --shared ${SHARED_DIR} --bin $<TARGET_FILE:sfftrace>
          --manifest reference/features/MANIFEST.tsv --only "^feat_opt_(base_(j1|p2_j1|P|d1)|ambient_d)")
set_tests_properties(ref.features_stochastic PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
add_test(NAME ref.mask_and_raw
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/outputs_check.py
          --shared ${SHARED_DIR} --bin $<TARGET_FILE:sfftrace>)
set_tests_properties(ref.mask_and_raw PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)

# NFF read directly: the SPD's .nff beside each .sff gives the .sff's reference picture (but
# lattice and sombrero, whose NFF lacks what their SFF holds).
add_reference_pictures(spd_nff reference/MANIFEST.tsv "^spd(1|2|def)_" SKIP "lattice|sombrero"
  SCENE_EXT .nff)

# SCN read directly: each .scn of the SCN manifest gives its reference picture (scn_texlocal
# has a face exactly on a checker cell boundary: it matches only with exact hit distances).
# scn_arealights (area lights) is compared statistically; scn_expr needs the C preprocessor
# (run automatically for its #define lines), so it is a test of its own that skips where cpp
# is not installed.
add_reference_pictures(scn reference/scn/MANIFEST.tsv "." SKIP "^scn_(expr|arealights)"
  SCENE_COLUMN scn)
add_test(NAME ref.scn_cpp
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/refcheck_or_skip.py
          --shared ${SHARED_DIR} --bin $<TARGET_FILE:sfftrace> --manifest reference/scn/MANIFEST.tsv
          --only "^scn_expr" --scene-column scn --needs cpp)
set_tests_properties(ref.scn_cpp PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
# The preprocessor from the command line: standard input, C/--cpp, a missing program.
add_test(NAME cli.scn_cpp
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scn_cpp_check.py --bin $<TARGET_FILE:sfftrace>)
set_tests_properties(cli.scn_cpp PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
add_test(NAME ref.scn_stochastic
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/stochastic_check.py
          --shared ${SHARED_DIR} --bin $<TARGET_FILE:sfftrace>
          --manifest reference/scn/MANIFEST.tsv --only "^scn_arealights")
set_tests_properties(ref.scn_stochastic PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

add_test(NAME cli.to_sff
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/convert_check.py --bin $<TARGET_FILE:sfftrace>
          ${PROJECT_SOURCE_DIR}/scenes/still_life.sff ${PROJECT_SOURCE_DIR}/scenes/patch_dome.sff
          ${PROJECT_SOURCE_DIR}/scenes/logo.sff ${SHARED_DIR}/spd/1/balls.nff
          ${SHARED_DIR}/spd/1/gears.nff ${SHARED_DIR}/scenes/demo.sff
          ${SHARED_DIR}/scenes/scn_csgdemo.sff)

add_test(NAME cli.movie
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/movie_check.py
          --bin $<TARGET_FILE:sfftrace> --scene ${PROJECT_SOURCE_DIR}/scenes/logo.sff)

# sfftrace diff against OpenImageIO's idiff on generated pairs, and its own options.
add_test(NAME cli.diff
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/diff_check.py --bin $<TARGET_FILE:sfftrace>)
set_tests_properties(cli.diff PROPERTIES TIMEOUT 300)

# Tiles (--tile, --crop) merged by sfftrace merge against whole renders, for every option.
add_test(NAME cli.tiles
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tiles_check.py --bin $<TARGET_FILE:sfftrace>
          --shared ${SHARED_DIR} --scene ${PROJECT_SOURCE_DIR}/scenes/logo.sff)
set_tests_properties(cli.tiles PROPERTIES TIMEOUT 900)

# The man page's option lists against --help.
add_test(NAME cli.man_page
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/man_page_check.py --bin $<TARGET_FILE:sfftrace>
          --man ${PROJECT_SOURCE_DIR}/docs/sfftrace.1)

add_test(NAME cli.convert
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/image_convert_check.py
          --bin $<TARGET_FILE:sfftrace> --scene ${PROJECT_SOURCE_DIR}/scenes/logo.sff)

# The bundled scenes have golden images of their own.
add_test(NAME golden.bundled
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/golden_check.py
          --bin $<TARGET_FILE:sfftrace> --scenes ${PROJECT_SOURCE_DIR}/scenes)
set_tests_properties(golden.bundled PROPERTIES TIMEOUT 300)

# The sfftrace launcher: arguments passed on, huge pages requested, a missing renderer reported.
add_test(NAME cli.launcher
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/launcher_check.py --bin $<TARGET_FILE:sfftrace>)
