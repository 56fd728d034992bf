find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(sfftrace_tests
  unit/reader_test.cpp
  unit/geometry_test.cpp
  unit/camera_test.cpp
  unit/image_io_test.cpp
  unit/render_test.cpp
)
target_link_libraries(sfftrace_tests PRIVATE sfftrace_core GTest::gtest_main)
gtest_discover_tests(sfftrace_tests DISCOVERY_TIMEOUT 60)

if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bad/CMakeLists.txt")
  add_subdirectory(bad)
endif()
add_subdirectory(images)
