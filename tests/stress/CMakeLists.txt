# The numerical stress suite (stress.py): one CTest test `stress.<case>` per case it lists, each
# rendering its scenes with sfftrace --check-finite and asserting the case's property. The
# timeout catches a hang.
find_program(PYTHON3 python3 REQUIRED)
set(stress_script "${CMAKE_CURRENT_SOURCE_DIR}/stress.py")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${stress_script}")
execute_process(COMMAND ${PYTHON3} ${stress_script} --list
                OUTPUT_VARIABLE stress_cases RESULT_VARIABLE stress_rc)
if(NOT stress_rc EQUAL 0)
  message(FATAL_ERROR "${stress_script} --list failed (${stress_rc})")
endif()
string(STRIP "${stress_cases}" stress_cases)
string(REPLACE "\n" ";" stress_cases "${stress_cases}")
foreach(name IN LISTS stress_cases)
  add_test(NAME stress.${name}
    COMMAND ${PYTHON3} ${stress_script} --bin $<TARGET_FILE:sfftrace> --case ${name})
  set_tests_properties(stress.${name} PROPERTIES LABELS "stress" TIMEOUT 300)
endforeach()
