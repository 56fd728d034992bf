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

# Scenes whose features are implemented. Not listed yet: those that need textures (issue 4),
# patches or text (issue 3): demo with t2, own_patchtest, scn_csgdemo.
add_reference_test(logo reference/MANIFEST.tsv "^logo_")
add_reference_test(demo_untextured reference/MANIFEST.tsv "^demo_256_t0")
add_reference_test(own_lightstest reference/MANIFEST.tsv "^own_lightstest_")
add_reference_test(scn_9dna reference/MANIFEST.tsv "^scn_9dna_")
add_reference_test(spd1 reference/MANIFEST.tsv "^spd1_")
add_reference_test(spd2_teapot reference/MANIFEST.tsv "^spd2_teapot_")
add_reference_test(spd_default reference/MANIFEST.tsv "^spddef_")
# Every feature picture but those that wait for textures (issue 4), patches (issue 3) or
# options of issue 6 (b1 b2, d, D, T, P, F, v, B, R).
add_reference_test(features reference/features/MANIFEST.tsv "."
  "^feat_(tex|obj_patch|xf_patch|csg_glass|opt_base|opt_ambient_d|opt_faces_b|refr_|surf_strauss)")

# The bundled scenes have golden images of their own.
add_test(NAME golden.bundled
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/golden_check.py
          --bin $<TARGET_FILE:sfftrace> --scenes ${PROJECT_SOURCE_DIR}/scenes)
set_tests_properties(golden.bundled PROPERTIES TIMEOUT 300)
