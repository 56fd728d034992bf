# Reference-image conformance: rows of ../shared/reference manifests rendered through rtrace's
# own option words and compared with idiff -fail 0.02 -failpercent 0.5. They skip (exit 77)
# when ../shared is not beside the checkout.
set(SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The shared folder with reference pictures")
find_program(PYTHON3 python3 REQUIRED)

# add_reference_test(NAME MANIFEST ONLY [SKIP]): ONLY and SKIP are regexes on picture names.
function(add_reference_test name manifest only)
  set(skip "^$")
  if(ARGC GREATER 3)
    set(skip "${ARGV3}")
  endif()
  add_test(NAME ref.${name}
    COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/refcheck_or_skip.py
            --shared ${SHARED_DIR} --bin $<TARGET_FILE:sfftrace>
            --manifest ${manifest} --only ${only} --skip ${skip})
  set_tests_properties(ref.${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endfunction()

# Every reference picture. Pictures with random samples (jitter, depth of field) are compared
# statistically; the B and R outputs by outputs_check.py (the manifest would write them beside
# the read-only scenes).
add_reference_test(main reference/MANIFEST.tsv ".")
add_reference_test(features reference/features/MANIFEST.tsv "."
  "^feat_(opt_base_(j1|p2_j1|P|d1|p2_BR)|opt_ambient_d)")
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
add_test(NAME ref.spd_nff
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/refcheck_or_skip.py
          --shared ${SHARED_DIR} --bin $<TARGET_FILE:sfftrace> --manifest reference/MANIFEST.tsv
          --only "^spd(1|2|def)_" --skip "lattice|sombrero" --scene-ext .nff)
set_tests_properties(ref.spd_nff PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)

# SCN read directly: each .scn of the SCN manifest gives its reference picture (scn_texlocal
# has a face exactly on a checker cell boundary: it matches only with exact hit distances).
# scn_arealights (area lights) is compared statistically; scn_expr needs the C preprocessor
# (run automatically for its #define lines), so it is a test of its own that skips where cpp
# is not installed.
add_test(NAME ref.scn
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/refcheck_or_skip.py
          --shared ${SHARED_DIR} --bin $<TARGET_FILE:sfftrace> --manifest reference/scn/MANIFEST.tsv
          --only "." --skip "^scn_(expr|arealights)" --scene-column scn)
set_tests_properties(ref.scn PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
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
