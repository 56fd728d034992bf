# Google Benchmark targets. The scripts beside them (run_bench.py, gen_scene.py) need no build.
find_package(benchmark REQUIRED)

# raw_rays measures Embree itself beside the renderer's queries, so it calls Embree directly.
add_executable(raw_rays raw_rays.cpp)
target_link_libraries(raw_rays PRIVATE sfftrace_app embree TBB::tbb benchmark::benchmark)
target_compile_definitions(raw_rays PRIVATE
  SFFTRACE_BENCH_DEFAULT_SCENE="${PROJECT_SOURCE_DIR}/scenes/logo.sff")

# Memory per phase and per container of a scene (bench/scaling.py runs it on generated scenes).
add_executable(scene_memory scene_memory.cpp)
target_link_libraries(scene_memory PRIVATE sfftrace_app)
