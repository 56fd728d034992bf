# Reference-image conformance: rows of ../shared/reference manifests rendered through rtrace's
# own option words and compared with idiff -fail 0.02 -failpercent 0.5. They skip (exit 77)
# when ../shared is not beside the checkout.
set(SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The shared folder with reference pictures")
find_program(PYTHON3 python3 REQUIRED)

function(add_reference_test name manifest only)
  add_test(NAME ref.${name}
    COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/refcheck_or_skip.py
            --shared ${SHARED_DIR} --bin $<TARGET_FILE:sfftrace>
            --manifest ${manifest} --only ${only})
  set_tests_properties(ref.${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endfunction()

# Scenes whose features the core renderer covers. Not listed yet: every scene that needs
# textures, patches, CSG, lists, transformations or text (issues 3 and 4) or options of
# issue 6.
add_reference_test(logo reference/MANIFEST.tsv "^logo_")
add_reference_test(demo_untextured reference/MANIFEST.tsv "^demo_256_t0")
add_reference_test(own_lightstest reference/MANIFEST.tsv "^own_lightstest_")
add_reference_test(scn_9dna reference/MANIFEST.tsv "^scn_9dna_")
add_reference_test(spd1 reference/MANIFEST.tsv "^spd1_")
add_reference_test(spd2_teapot reference/MANIFEST.tsv "^spd2_teapot_")
add_reference_test(spd_default reference/MANIFEST.tsv "^spddef_")
add_reference_test(features_core reference/features/MANIFEST.tsv
  "^feat_(cam_|obj_(box|cone|cylinder|polygon|polyblock|sphere|triangles)|light_|surf_(metal|flags)|shadows_|opt_depth|opt_faces\\.|opt_faces_n1|opt_ambient\\.)")

# The bundled scenes have golden images of their own.
add_test(NAME golden.bundled
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/golden_check.py
          --bin $<TARGET_FILE:sfftrace> --scenes ${PROJECT_SOURCE_DIR}/scenes)
set_tests_properties(golden.bundled PROPERTIES TIMEOUT 300)
