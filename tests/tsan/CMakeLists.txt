# The ThreadSanitizer canary: a deliberately racy program whose race must be reported with the
# options and suppressions the TSan tests run under (TSAN_OPTIONS, set by the caller: see
# docs/robustness.md). Each test passes only when the report names the canary's own write.
add_executable(sfftrace_tsan_canary canary.cpp)
target_include_directories(sfftrace_tsan_canary PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(sfftrace_tsan_canary PRIVATE embree TBB::tbb)
foreach(mode tbb embree)
  add_test(NAME tsan.canary_${mode} COMMAND sfftrace_tsan_canary ${mode})
  set_tests_properties(tsan.canary_${mode} PROPERTIES
    PASS_REGULAR_EXPRESSION "SUMMARY: ThreadSanitizer: data race [^\n]*tests/tsan/canary\\.cpp")
endforeach()
