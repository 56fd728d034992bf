cmake_minimum_required(VERSION 3.20)
project(sfftrace VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(SFFTRACE_BUILD_TESTS "Build the test suite" ON)

find_package(embree 3.13 REQUIRED)
find_package(TBB REQUIRED)
find_package(glm REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian 12 builds OIIO with OpenCV but does not depend on libopencv-dev, so the target names
# an include directory that does not exist; drop it.
foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(_value OpenImageIO::OpenImageIO ${_prop})
  if(_value)
    list(FILTER _value EXCLUDE REGEX "opencv4")
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${_prop} "${_value}")
  endif()
endforeach()
find_package(OpenSubdiv 3.5 REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_compile_options(-Wall -Wextra)
# Keep double-precision results independent of the compiler's FMA contraction choices.
add_compile_options(-ffp-contract=off)
# Nothing reads errno after a maths function; without it sqrt is one instruction and vectorises.
add_compile_options(-fno-math-errno)
# ThreadSanitizer (clang): the C++ code instrumented (not the launcher, linked statically) and
# tests/tsan's tests added; docs/robustness.md says what runs under it.
option(SFFTRACE_TSAN "Build with ThreadSanitizer and add the tests of tests/tsan" OFF)
if(SFFTRACE_TSAN)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fsanitize=thread>)
  add_link_options($<$<LINK_LANGUAGE:CXX>:-fsanitize=thread>)
endif()

# OpenImageIO lives in a module loaded on first use (src/image/oiio_module.h says why). It is
# built beside the sfftrace executable, where the loader looks first.
add_library(sfftrace_oiio MODULE src/image/oiio_module.cpp)
target_include_directories(sfftrace_oiio PRIVATE src)
target_link_libraries(sfftrace_oiio PRIVATE OpenImageIO::OpenImageIO)
set_target_properties(sfftrace_oiio PROPERTIES CXX_VISIBILITY_PRESET hidden)
# OpenSubdiv likewise, loaded only to tessellate patches (src/geometry/osd_module.h says why);
# the patch evaluation it calls back into is compiled into it.
add_library(sfftrace_osd MODULE src/geometry/osd_module.cpp src/geometry/patch.cpp)
target_include_directories(sfftrace_osd PRIVATE src)
target_link_libraries(sfftrace_osd PRIVATE OpenSubdiv::osdCPU glm::glm)
set_target_properties(sfftrace_osd PROPERTIES CXX_VISIBILITY_PRESET hidden)

# The layers of src/, one static library each, from the bottom up (docs/architecture.md draws
# the graph). A layer sees only its own headers and those of the layers below it that it names:
# its include directory (<build>/layers/<layer>) links to just its own folders of src/, and the
# layers it links add theirs, so including a header of a layer not below fails to build.
set(SFFTRACE_MODULE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/image/oiio_module.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/osd_module.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/app/main.cpp)
function(sfftrace_add_layer layer)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "FOLDERS;LAYERS;LIBRARIES")
  set(root ${PROJECT_BINARY_DIR}/layers/${layer})
  file(MAKE_DIRECTORY ${root})
  set(sources "")
  foreach(folder IN LISTS ARG_FOLDERS)
    file(GLOB folder_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${folder}/*.cpp)
    list(APPEND sources ${folder_sources})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/src/${folder} ${root}/${folder} SYMBOLIC)
  endforeach()
  list(REMOVE_ITEM sources ${SFFTRACE_MODULE_SOURCES})
  add_library(sfftrace_${layer} STATIC ${sources})
  target_include_directories(sfftrace_${layer} PUBLIC ${root})
  list(TRANSFORM ARG_LAYERS PREPEND sfftrace_)
  target_link_libraries(sfftrace_${layer} PUBLIC ${ARG_LAYERS} ${ARG_LIBRARIES})
endfunction()

sfftrace_add_layer(util FOLDERS util LIBRARIES glm::glm ${CMAKE_DL_LIBS})
sfftrace_add_layer(scene FOLDERS scene LAYERS util)
sfftrace_add_layer(readers FOLDERS sff scn nff LAYERS scene util)
sfftrace_add_layer(geometry FOLDERS geometry LAYERS scene util)
sfftrace_add_layer(embree FOLDERS embree LAYERS geometry util LIBRARIES embree)
sfftrace_add_layer(image FOLDERS image LAYERS util LIBRARIES PNG::PNG)
sfftrace_add_layer(texture FOLDERS texture LAYERS image scene util)
sfftrace_add_layer(render FOLDERS render LAYERS geometry texture image scene util
                   LIBRARIES TBB::tbb)
sfftrace_add_layer(app FOLDERS app LAYERS render readers embree geometry texture image scene
                   util LIBRARIES TBB::tbb nlohmann_json::nlohmann_json)
target_compile_definitions(sfftrace_util PUBLIC SFFTRACE_VERSION="${PROJECT_VERSION}")
# The modules are loaded at run time (util/module.*), so every build of the layers builds them.
add_dependencies(sfftrace_util sfftrace_oiio sfftrace_osd)

# Executables elsewhere in the build tree (tests, benchmarks) find the module in its build
# directory, named at compile time (ASan's dlopen interceptor would defeat an RPATH).
target_compile_definitions(sfftrace_util PRIVATE
  SFFTRACE_MODULE_BUILD_DIR="$<TARGET_FILE_DIR:sfftrace_oiio>"
  SFFTRACE_BUILD_TREE="${PROJECT_BINARY_DIR}")

# The renderer, and the sfftrace command that starts it with huge pages (launcher.c says why);
# the two stay side by side, in the build tree and installed.
add_executable(sfftrace-render src/app/main.cpp)
target_link_libraries(sfftrace-render PRIVATE sfftrace_app)
add_executable(sfftrace src/app/launcher.c)
add_dependencies(sfftrace sfftrace-render)
# The name the CMake package gives it, for this project's own image tests.
add_executable(sfftrace::sfftrace ALIAS sfftrace)
# Linked statically where the toolchain can (not in sanitizer builds), the launcher starts
# without the dynamic loader: 0.7 ms less per run on the development machine.
include(CheckCSourceCompiles)
set(CMAKE_REQUIRED_LINK_OPTIONS -static)
check_c_source_compiles("int main(void) { return 0; }" SFFTRACE_STATIC_LAUNCHER)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(SFFTRACE_STATIC_LAUNCHER)
  target_link_options(sfftrace PRIVATE -static)
endif()

include(GNUInstallDirs)
install(TARGETS sfftrace EXPORT sfftraceTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS sfftrace-render RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS sfftrace_oiio sfftrace_osd LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/sfftrace)
# Debian installs man pages compressed (gzip -n: no time stamp, the same bytes every build).
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/sfftrace.1.gz
  COMMAND sh -c "gzip -9 -n -c '${PROJECT_SOURCE_DIR}/docs/sfftrace.1' > '${PROJECT_BINARY_DIR}/sfftrace.1.gz'"
  DEPENDS docs/sfftrace.1 VERBATIM)
add_custom_target(sfftrace_man_page ALL DEPENDS ${PROJECT_BINARY_DIR}/sfftrace.1.gz)
install(FILES ${PROJECT_BINARY_DIR}/sfftrace.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

# The CMake package (cmake/sfftraceConfig.cmake.in): sfftrace::sfftrace and
# sfftrace_add_image_test, installed under lib/cmake/sfftrace and usable from this build tree
# too (sfftrace_DIR=<build>).
include(CMakePackageConfigHelpers)
set(SFFTRACE_PACKAGE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/sfftrace)
set(SFFTRACE_IMAGE_TEST_FILES cmake/sfftraceImageTest.cmake cmake/sfftraceRunImageTest.cmake)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/sfftraceConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
set(SFFTRACE_CONFIG_MODULE_DIR "\${CMAKE_CURRENT_LIST_DIR}")
configure_package_config_file(cmake/sfftraceConfig.cmake.in
  ${PROJECT_BINARY_DIR}/install-config/sfftraceConfig.cmake INSTALL_DESTINATION ${SFFTRACE_PACKAGE_DIR})
install(EXPORT sfftraceTargets NAMESPACE sfftrace:: DESTINATION ${SFFTRACE_PACKAGE_DIR})
install(FILES ${PROJECT_BINARY_DIR}/install-config/sfftraceConfig.cmake
              ${PROJECT_BINARY_DIR}/sfftraceConfigVersion.cmake ${SFFTRACE_IMAGE_TEST_FILES}
        DESTINATION ${SFFTRACE_PACKAGE_DIR})
set(SFFTRACE_CONFIG_MODULE_DIR ${PROJECT_SOURCE_DIR}/cmake)
configure_package_config_file(cmake/sfftraceConfig.cmake.in ${PROJECT_BINARY_DIR}/sfftraceConfig.cmake
  INSTALL_DESTINATION ${PROJECT_BINARY_DIR} INSTALL_PREFIX ${PROJECT_BINARY_DIR})
export(EXPORT sfftraceTargets NAMESPACE sfftrace:: FILE ${PROJECT_BINARY_DIR}/sfftraceTargets.cmake)

# cpack -G DEB: a Debian package of the above, installed under /usr; dpkg-shlibdeps derives its
# dependencies (the runtime packages of Embree, TBB, OpenImageIO, OpenSubdiv) from the binaries.
set(CPACK_PACKAGE_NAME sfftrace)
set(CPACK_PACKAGE_VENDOR "sfftrace")
set(CPACK_PACKAGE_CONTACT "sfftrace maintainers <sfftrace@users.noreply.github.com>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Renders RTrace SFF, SCN and NFF scenes with Embree")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
  "sfftrace renders the SFF scenes of the RTrace ray tracer (and SCN and NFF scenes) into the same\n pictures as rtrace, with Intel Embree, and compares images as idiff does (sfftrace diff).\n Its CMake package adds image tests to CTest suites (sfftrace_add_image_test).")
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
include(CPack)

option(SFFTRACE_BUILD_BENCHMARKS "Build the Google Benchmark targets in bench/" ON)
if(SFFTRACE_BUILD_BENCHMARKS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()

if(SFFTRACE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# libFuzzer targets for the readers and the builder (clang only; see docs/robustness.md).
option(SFFTRACE_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
if(SFFTRACE_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
