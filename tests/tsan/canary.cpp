// Deliberately racy: two tasks write one variable with no synchronisation, through the
// annotations the renderer uses (util/thread_sanitizer.h), with TSan's options and suppressions
// as the other tests have them. Its test passes only when ThreadSanitizer reports the race, so
// the annotations and the suppressions are shown to leave a race between tasks visible.
//   sfftrace_tsan_canary tbb      two tasks of a tbb::parallel_for (as src/render/sampler.cpp)
//   sfftrace_tsan_canary embree   bounds callbacks of Embree's BVH build (as src/embree)
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include "util/thread_sanitizer.h"

namespace {

int shared = 0;

// The renderer's loops: each task is one of two bands. Both tasks wait until both have started
// (relaxed atomics, no happens-before edge), so that they run on two threads.
void RaceInTbbTasks() {
    std::atomic<int> started{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, 2, 1),
                      sfft::tsan::TbbBody([&](const tbb::blocked_range<int>& r) {
                          started.fetch_add(1, std::memory_order_relaxed);
                          const auto giveUp =
                              std::chrono::steady_clock::now() + std::chrono::seconds(10);
                          while (started.load(std::memory_order_relaxed) < 2 &&
                                 std::chrono::steady_clock::now() < giveUp)
                              std::this_thread::yield();
                          shared = r.begin() + 1;  // the race
                      }),
                      tbb::simple_partitioner());
}

sfft::tsan::TaskHandoff bvhBuild;

// Embree's BVH build, annotated as src/embree/embree_scene.cpp annotates it: enough user
// primitives that it computes their bounds in parallel.
void RaceInBoundsCallbacks() {
    RTCDevice device;
    {
        const sfft::tsan::IgnoredAccesses embreeOwn;
        device = rtcNewDevice(nullptr);
    }
    RTCScene scene = rtcNewScene(device);
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(geom, 200000);
    rtcSetGeometryBoundsFunction(
        geom,
        [](const RTCBoundsFunctionArguments* args) {
            bvhBuild.TaskStarts();
            const float x = static_cast<float>(args->primID);
            *args->bounds_o = RTCBounds{x, 0.0f, 0.0f, 0.0f, x + 1.0f, 1.0f, 1.0f, 0.0f};
            shared = static_cast<int>(args->primID);  // the race
            bvhBuild.TaskFinished();
        },
        nullptr);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    bvhBuild.WorkHandedToTasks();
    rtcCommitScene(scene);
    bvhBuild.AllTasksFinished();
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
}

}  // namespace

int main(int argc, char** argv) {
    const char* mode = argc == 2 ? argv[1] : "";
    void (*race)() = std::strcmp(mode, "tbb") == 0      ? RaceInTbbTasks
                     : std::strcmp(mode, "embree") == 0 ? RaceInBoundsCallbacks
                                                        : nullptr;
    if (!race) {
        std::fprintf(stderr, "usage: sfftrace_tsan_canary tbb|embree\n");
        return 2;
    }
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
    race();
    std::printf("no race reported (last write %d)\n", shared);
    return 0;
}
