// Happens-before edges that ThreadSanitizer cannot see by itself. Debian's libtbb and libembree3
// are not instrumented, so TSan misses the synchronisation inside them: a TBB task's body is
// copied by the thread that spawns the task and run by the thread that takes it, and a parallel
// loop returns once all its tasks are done. Without these annotations TSan reports each such
// handoff as a data race (docs/robustness.md, "ThreadSanitizer"). Outside a TSan build they are
// nothing.
//
// The edges are atomic operations (a release store or increment, an acquire load), which TSan
// models: a release store replaces what was released at its address before, where
// __tsan_release would add to it, and TBB reuses the memory of its tasks.
#pragma once

#include <utility>

#if defined(__SANITIZE_THREAD__)
#define SFFTRACE_THREAD_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define SFFTRACE_THREAD_SANITIZER 1
#endif
#endif

#ifdef SFFTRACE_THREAD_SANITIZER
#include <atomic>
#include <type_traits>

// TSan's runtime (no public header declares them): the calling thread's memory accesses are
// not checked nor recorded in between.
extern "C" void __tsan_ignore_thread_begin();
extern "C" void __tsan_ignore_thread_end();
#endif

namespace sfft::tsan {

#ifdef SFFTRACE_THREAD_SANITIZER
// The calling thread's memory accesses are not checked nor recorded while one lives: for data
// of an uninstrumented library that it accesses through libstdc++, whose calls TSan cannot tell
// from ours, and for callbacks that such a library runs on threads of its own with no handoff
// TSan can see, where they only read what nothing writes meanwhile.
class IgnoredAccesses {
  public:
    IgnoredAccesses() { __tsan_ignore_thread_begin(); }
    ~IgnoredAccesses() { __tsan_ignore_thread_end(); }
    IgnoredAccesses(const IgnoredAccesses&) = delete;
    IgnoredAccesses& operator=(const IgnoredAccesses&) = delete;
};

// A TBB body whose handoffs TSan sees. TBB copies the body into every task it spawns, on the
// spawning thread: the copy is the work handed to that task, which its run acquires. Every run
// releases its end to the body first made, the temporary passed to the parallel call, whose
// destructor (once the call has returned or thrown) acquires the end of them all.
template <class Body>
class AnnotatedTbbBody {
    // The copy is not checked (see Source): nothing of ours may run in it.
    static_assert(std::is_trivially_copyable_v<Body>, "a TBB body captures by reference");

  public:
    explicit AnnotatedTbbBody(Body body) : body_(std::move(body)), first_(this) { WorkHanded(); }
    AnnotatedTbbBody(const AnnotatedTbbBody& other) : body_(Source(other)), first_(other.first_) {
        __tsan_ignore_thread_end();
        WorkHanded();
    }
    AnnotatedTbbBody& operator=(const AnnotatedTbbBody&) = delete;
    ~AnnotatedTbbBody() {
        if (first_ == this) finished_.load(std::memory_order_acquire);  // all TBB tasks finished
    }

    template <class... Args>
    void operator()(Args&&... args) const {
        handed_.load(std::memory_order_acquire);  // a TBB task starts with the work handed to it
        struct Finished {
            const AnnotatedTbbBody* first;
            ~Finished() { first->finished_.fetch_add(1, std::memory_order_release); }
        } finished{first_};  // a TBB task finished (also when it throws)
        body_(std::forward<Args>(args)...);
    }

  private:
    void WorkHanded() { handed_.store(0, std::memory_order_release); }  // to a TBB task
    // Before a copy is made. The copying thread runs the task it splits (or made the body), so
    // it acquires what was handed with it. TBB allocates tasks from pools of its own, so the
    // copy's memory may last have been used on another thread with no edge that TSan sees: the
    // copy is not checked nor recorded (until the constructor's body; what TBB's own code left
    // there is covered by tests/tsan/suppressions.txt).
    static const Body& Source(const AnnotatedTbbBody& source) {
        source.handed_.load(std::memory_order_acquire);
        __tsan_ignore_thread_begin();
        return source.body_;
    }

    Body body_;  // first: constructed through Source
    const AnnotatedTbbBody* first_;
    std::atomic<char> handed_;
    mutable std::atomic<int> finished_{0};
};

// The body to pass to tbb::parallel_for, as a temporary: tbb::parallel_for(range,
// TbbBody([&](...) { ... }), partitioner).
template <class Body>
AnnotatedTbbBody<Body> TbbBody(Body body) {
    return AnnotatedTbbBody<Body>(std::move(body));
}
#else
class IgnoredAccesses {
  public:
    IgnoredAccesses() {}  // user-provided: not an unused variable
};

template <class Body>
Body TbbBody(Body body) {
    return body;
}
#endif

}  // namespace sfft::tsan
