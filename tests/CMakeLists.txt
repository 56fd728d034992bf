find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB SFFTRACE_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
add_executable(sfftrace_tests ${SFFTRACE_UNIT_TESTS})
target_link_libraries(sfftrace_tests PRIVATE sfftrace_core GTest::gtest_main)
gtest_discover_tests(sfftrace_tests DISCOVERY_TIMEOUT 60)

if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bad/CMakeLists.txt")
  add_subdirectory(bad)
endif()
add_subdirectory(images)
add_subdirectory(stress)
# The ThreadSanitizer canary (-DSFFTRACE_TSAN=ON; docs/robustness.md).
if(SFFTRACE_TSAN)
  add_subdirectory(tsan)
endif()
add_subdirectory(package)
add_subdirectory(farm)
