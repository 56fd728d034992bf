// Deliberately racy: two tasks write one variable with no synchronisation, through the
// annotations the renderer uses (util/thread_sanitizer.h), with TSan's options and suppressions
// as the other tests have them. Its test passes only when ThreadSanitizer reports the race, so
// the annotations and the suppressions are shown to leave a race between tasks visible.
//   sfftrace_tsan_canary tbb      two tasks of a tbb::parallel_for (as src/render/sampler.cpp)
//   sfftrace_tsan_canary embree   the same, on threads that have just run the bounds callbacks
//                                 of an Embree BVH build, unchecked (as src/embree)
//
// ThreadSanitizer does not report every race it could see: Debian's LLVM 14 runtime missed a
// share of single tries of this very race (docs/robustness.md). So the canary tries up to
// kTries times, each time on variables of its own; halt_on_error ends it at the first report.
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

constexpr int kTries = 20;

struct Try {
    int shared = 0;
    std::atomic<int> writers{0}, builders{0};
};
Try tries[kTries];

// Counts the caller in and waits, up to two seconds, for a second thread to arrive. Relaxed
// atomics: no happens-before edge. Each waits for the other, so that two threads take part even
// on a loaded machine, where one could otherwise run all the work before the other wakes.
void WaitForASecondThread(std::atomic<int>& arrivals) {
    arrivals.fetch_add(1, std::memory_order_relaxed);
    const auto giveUp = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (arrivals.load(std::memory_order_relaxed) < 2 &&
           std::chrono::steady_clock::now() < giveUp)
        std::this_thread::yield();
}

// The renderer's loops: each task is one of two bands.
void RaceInTbbTasks(Try& attempt) {
    tbb::parallel_for(tbb::blocked_range<int>(0, 2, 1),
                      sfft::tsan::TbbBody([&attempt](const tbb::blocked_range<int>& r) {
                          WaitForASecondThread(attempt.writers);
                          attempt.shared = r.begin() + 1;  // the race
                      }),
                      tbb::simple_partitioner());
}

// Embree's BVH build with the renderer's bounds callbacks, unchecked (tsan::IgnoredAccesses),
// enough user primitives that both threads run some, then the race: the callbacks leave the
// threads that ran them checked.
void RaceAfterBoundsCallbacks(Try& attempt) {
    static const RTCDevice device = [] {
        const sfft::tsan::IgnoredAccesses embreeOwn;
        return rtcNewDevice(nullptr);
    }();
    RTCScene scene = rtcNewScene(device);
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(geom, 200000);
    rtcSetGeometryUserData(geom, &attempt);
    rtcSetGeometryBoundsFunction(
        geom,
        [](const RTCBoundsFunctionArguments* args) {
            const sfft::tsan::IgnoredAccesses readsTheSceneOnly;
            const float x = static_cast<float>(args->primID);
            *args->bounds_o = RTCBounds{x, 0.0f, 0.0f, 0.0f, x + 1.0f, 1.0f, 1.0f, 0.0f};
            Try& attempt = *static_cast<Try*>(args->geometryUserPtr);
            thread_local const Try* arrivedIn = nullptr;
            if (arrivedIn != &attempt) {
                arrivedIn = &attempt;
                WaitForASecondThread(attempt.builders);
            }
        },
        nullptr);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene);
    rtcReleaseScene(scene);
    RaceInTbbTasks(attempt);
}

}  // namespace

int main(int argc, char** argv) {
    const char* mode = argc == 2 ? argv[1] : "";
    void (*race)(Try&) = std::strcmp(mode, "tbb") == 0      ? RaceInTbbTasks
                         : std::strcmp(mode, "embree") == 0 ? RaceAfterBoundsCallbacks
                                                            : nullptr;
    if (!race) {
        std::fprintf(stderr, "usage: sfftrace_tsan_canary tbb|embree\n");
        return 2;
    }
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
    for (Try& attempt : tries) race(attempt);
    std::printf("no race reported in %d tries\n", kTries);
    return 0;
}
