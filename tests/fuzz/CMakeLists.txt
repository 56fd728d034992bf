# libFuzzer targets (tests/fuzz/fuzz_scene.cpp): the scene readers and the scene builder, one
# per language (sfftrace_fuzz_sff, sfftrace_fuzz_nff, sfftrace_fuzz_scn), and SFF scenes
# rendered small (sfftrace_fuzz_render). clang only (libFuzzer is clang's; on Debian 12: clang
# and libclang-rt-14-dev). The sources are compiled here again, with libFuzzer's coverage and
# the sanitizers of SFFTRACE_FUZZ_SANITIZERS. Run them with tests/fuzz/run_fuzzers.py (see
# docs/robustness.md).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SFFTRACE_BUILD_FUZZERS needs clang (libFuzzer): configure with "
                      "-DCMAKE_CXX_COMPILER=clang++; the compiler is ${CMAKE_CXX_COMPILER_ID}")
endif()
set(SFFTRACE_FUZZ_SANITIZERS "address,undefined" CACHE STRING
    "Sanitizers the fuzz targets are built with (-fsanitize=...), besides libFuzzer's coverage")

# Every module, compiled again with libFuzzer's coverage and the sanitizers.
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*/*.cpp)
list(REMOVE_ITEM fuzz_sources ${PROJECT_SOURCE_DIR}/src/app/main.cpp
     ${PROJECT_SOURCE_DIR}/src/image/oiio_module.cpp
     ${PROJECT_SOURCE_DIR}/src/geometry/osd_module.cpp)
add_library(sfftrace_fuzz_core STATIC ${fuzz_sources})
target_include_directories(sfftrace_fuzz_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(sfftrace_fuzz_core PUBLIC embree TBB::tbb glm::glm PNG::PNG
                                                ${CMAKE_DL_LIBS})
# OpenImageIO and OpenSubdiv stay in their (uninstrumented) modules, found in their build
# directory.
target_compile_definitions(sfftrace_fuzz_core PRIVATE
  SFFTRACE_MODULE_BUILD_DIR="$<TARGET_FILE_DIR:sfftrace_oiio>"
  SFFTRACE_BUILD_TREE="${PROJECT_BINARY_DIR}")
add_dependencies(sfftrace_fuzz_core sfftrace_oiio sfftrace_osd)
set(fuzz_flags -fsanitize=${SFFTRACE_FUZZ_SANITIZERS} -fno-sanitize-recover=all
               -fno-omit-frame-pointer -g)
target_compile_options(sfftrace_fuzz_core PUBLIC ${fuzz_flags})
# As in OSS-Fuzz: limits that keep every input quick under the sanitizers (src/scn's torus
# facets) are lowered.
target_compile_definitions(sfftrace_fuzz_core PUBLIC FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
target_compile_options(sfftrace_fuzz_core PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(sfftrace_fuzz_core PUBLIC -fsanitize=${SFFTRACE_FUZZ_SANITIZERS})

set(formats sff nff scn render)
foreach(index RANGE 3)
  list(GET formats ${index} format)
  add_executable(sfftrace_fuzz_${format} fuzz_scene.cpp)
  target_compile_definitions(sfftrace_fuzz_${format} PRIVATE
    SFFTRACE_FUZZ_FORMAT=${index}
    SFFTRACE_FUZZ_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data/text3d")
  target_compile_options(sfftrace_fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_options(sfftrace_fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(sfftrace_fuzz_${format} PRIVATE sfftrace_fuzz_core)
endforeach()
add_custom_target(sfftrace_fuzzers
  DEPENDS sfftrace_fuzz_sff sfftrace_fuzz_nff sfftrace_fuzz_scn sfftrace_fuzz_render)
