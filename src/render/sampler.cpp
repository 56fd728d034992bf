#include "render/sampler.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <new>
#include <optional>
#include <stdexcept>
#include <string>

#include "render/coverage.h"
#include "util/roundoff.h"
#include "util/thread_sanitizer.h"
#include "util/uninitialized_allocator.h"

namespace sfft {

namespace {

// The side of the squares of corners traced together: 16 rays, one of Embree's packets on
// AVX-512 (two on AVX2).
constexpr int kSquare = 4;

struct Pixel {
    Rgb color{0.0};
    double missed = 0.0;
};

// A corner sample as the corner rows keep it: the colour in floats, 16 bytes instead of 32 (the
// corner rows are, after the image, the render's largest fresh memory).
struct StoredSample {
    float r, g, b;
    int prim;

    StoredSample() = default;
    StoredSample(const Sample& s)
        : r(static_cast<float>(s.color.r)),
          g(static_cast<float>(s.color.g)),
          b(static_cast<float>(s.color.b)),
          prim(s.prim) {}
    operator Sample() const { return {Rgb(r, g, b), prim}; }
};

class PixelSampler {
  public:
    PixelSampler(const Tracer& tracer, const CameraModel& camera, const RenderOptions& options)
        : tracer_(tracer),
          camera_(camera),
          options_(options),
          coverage_(tracer.Scene(), camera, options.width, options.height) {
        divisions_ = 1 << options.samplingLevels;
        threshold_ = 3.0 * options.aliasThreshold * options.aliasThreshold;
        contrast_ = options.aliasThreshold < 0.0;
        serpentine_ = tracer.SamplesDependOnOrder();
        // Four background corners never differ, so only fixed supersampling refines them.
        backgroundIsFinal_ =
            options.samplingLevels == 0 || options.antialias != AntialiasMode::Fixed;
        const Sample background = StoredSample(tracer.Background());
        Pixel pixel;
        Average(background, background, background, background, 4, &pixel);
        Store(pixel, backgroundPixel_, &backgroundMissed_);
    }

    // The eye ray of image-plane position (x, y) in corner units, and the random numbers
    // that go on to shade it: they come from its position on the finest sampling lattice, so
    // shared positions give shared results.
    struct EyeRay {
        Ray ray;
        Rng rng{0};
    };
    EyeRay RayAt(double x, double y, double delta) const {
        const auto lx = static_cast<std::uint64_t>(std::llround(x * divisions_ * 2));
        const auto ly = static_cast<std::uint64_t>(std::llround(y * divisions_ * 2));
        EyeRay eye;
        eye.rng = Rng(options_.seed, lx, ly, 0);
        if (options_.jitter) {
            x += (eye.rng.Uniform() - 0.5) * delta;
            y += (eye.rng.Uniform() - 0.5) * delta;
        }
        eye.ray = camera_.RayThrough(x, y, eye.rng);
        return eye;
    }

    // The sample at (x, y) (see RayAt), traced against all objects or only the listed ones.
    Sample At(double x, double y, double delta, const int* ids, int idCount,
              ThreadContext& tc) const {
        EyeRay eye = RayAt(x, y, delta);
        if (ids && options_.supersampleScope != SupersampleScope::Scene)
            return tracer_.TraceEyeAmong(eye.ray, ids, idCount, eye.rng, tc);
        return tracer_.TraceEye(eye.ray, eye.rng, tc);
    }

    // The corner samples of image rows [y0, y1) into `rows` (row y at (y - y0) * (width + 1)).
    // Neighbouring rays are coherent: each batch of them is intersected together, then shaded
    // together (Tracer::ShadeEyes). Where a sample's shading depends on those shaded before it (the
    // reference's caches, Tracer::SamplesDependOnOrder), the walk is serpentine as the reference
    // walks the image. Otherwise it takes strips of kSquare rows, each in squares of kSquare x
    // kSquare corners from left to right, and a strip starts a batch: a square is then one of
    // Embree's 16-ray packets, more compact than 16 rays along a row. Corners no primitive covers
    // are background at once.
    void CornerRows(int y0, int y1, StoredSample* rows, ThreadContext& tc) const {
        constexpr int kChunk = Tracer::kEyeBatch;
        EyeRay eyes[kChunk];
        Ray rays[kChunk];
        Hit hits[kChunk];
        bool found[kChunk];
        size_t where[kChunk];
        int n = 0;
        Rng* rngs[kChunk];
        Sample samples[kChunk];
        auto flush = [&]() {
            tracer_.FindEyeHits(rays, n, hits, found);
            for (int k = 0; k < n; ++k) rngs[k] = &eyes[k].rng;
            tracer_.ShadeEyes(rays, hits, found, rngs, n, samples, tc);
            for (int k = 0; k < n; ++k) rows[where[k]] = samples[k];
            n = 0;
        };
        const int w = options_.width, pitch = w + 1;
        const StoredSample background = tracer_.Background();
        std::uint64_t culled = 0;
        // `count` corners of row y from x on, in the direction `step`: background where the
        // coverage says so (which it says alike for a coverage tile's corners), else traced.
        auto walk = [&](int y, int x, int count, int step) {
            StoredSample* row = rows + static_cast<size_t>(y - y0) * pitch;
            for (int i = 0; i < count;) {
                const int at = x + i * step;
                if (!coverage_.MayHit(at, y)) {
                    const int same = std::min(EyeCoverage::SameTileCount(at, step), count - i);
                    std::fill_n(row + (step > 0 ? at : at - same + 1), same, background);
                    culled += same;
                    i += same;
                    continue;
                }
                eyes[n] = RayAt(at, y, 1.0);
                rays[n] = eyes[n].ray;
                where[n] = static_cast<size_t>(row - rows) + at;
                if (++n == kChunk) flush();
                ++i;
            }
        };
        if (serpentine_) {
            for (int y = y0; y < y1; ++y) {
                if (y % 2 == 0)
                    walk(y, 0, w + 1, 1);
                else
                    walk(y, w, w + 1, -1);
            }
        } else {
            // Strips from multiples of kSquare on, each within one row of coverage tiles (8
            // corners high), which then cull whole squares and leave the others aligned.
            for (int top = y0, bottom; top < y1; top = bottom) {
                bottom = std::min((top / kSquare + 1) * kSquare, y1);
                for (int left = 0; left <= w; left += kSquare)
                    for (int y = top; y < bottom; ++y)
                        walk(y, left, std::min(kSquare, pitch - left), 1);
                if (n > 0) flush();
            }
        }
        if (n > 0) flush();
        tracer_.CountMissedEyes(culled, tc);
    }

    // A pixel from its four corner samples: its colour and the share of its samples that
    // missed every object (the reference's background mask). The mean of the corners is
    // inlined into the row loop; refinement is not.
    void Resolve(int x, int y, const StoredSample& p0, const StoredSample& p2,
                 const StoredSample& p6, const StoredSample& p8, float* rgb, float* missed,
                 ThreadContext& tc) const {
        // Every miss is the background sample (prim -1): most pixels of a sparse scene.
        if (backgroundIsFinal_ && (p0.prim & p2.prim & p6.prim & p8.prim) < 0) {
            for (int c = 0; c < 3; ++c) rgb[c] = backgroundPixel_[c];
            *missed = backgroundMissed_;
            return;
        }
        Pixel pixel;
        if (options_.samplingLevels == 0)
            Average(p0, p2, p6, p8, 4, &pixel);
        else
            Refine(x, y, p0, p2, p6, p8, &pixel, tc);
        Store(pixel, rgb, missed);
    }

    // Whether every pixel between corner rows y - 1 and y resolves to the background pixel
    // (BackgroundRgb): no corner of either row is traced, and background corners are final.
    bool BackgroundRow(int y) const {
        return backgroundIsFinal_ && !coverage_.RowMayHit(y - 1) && !coverage_.RowMayHit(y);
    }
    const float* BackgroundRgb() const { return backgroundPixel_; }

    // Resolves pixel rows [top, bottom) into `out` (pixel row y - 1 from corner rows y - 1 and
    // y): the corner rows top and bottom are `upperEdge` and `lowerEdge`, those between them
    // `inner`. Rows the film does not take in place are resolved into `scratch` (width RGB
    // floats), which `scratchIsBackground` says holds the background row already.
    void ResolveBand(int top, int bottom, const StoredSample* upperEdge,
                     const StoredSample* lowerEdge, const StoredSample* inner, Film::Band& out,
                     float* scratch, bool* scratchIsBackground, ThreadContext& tc) const {
        const int w = options_.width;
        auto row = [&](int y) -> const StoredSample* {
            if (y == top) return upperEdge;
            if (y == bottom) return lowerEdge;
            return inner + static_cast<size_t>(y - top - 1) * (w + 1);
        };
        for (int y = top + 1; y <= bottom; ++y) {
            const StoredSample* above = row(y - 1);
            const StoredSample* below = row(y);
            const bool keep = out.Keeps(y - 1);
            float* colours = out.Colours(y - 1, scratch);
            const bool inScratch = colours == scratch;
            const bool backgroundRow = !options_.wantRaw && !options_.wantMask && BackgroundRow(y);
            if (backgroundRow && !(inScratch && *scratchIsBackground))
                for (int x = 0; x < w; ++x)
                    std::copy(backgroundPixel_, backgroundPixel_ + 3, &colours[x * 3]);
            if (inScratch) *scratchIsBackground = backgroundRow;
            for (int x = 1; x <= w && !backgroundRow; ++x) {
                float missed;
                Resolve(x, y, above[x - 1], above[x], below[x - 1], below[x], &colours[(x - 1) * 3],
                        &missed, tc);
                if (!keep) continue;
                // The raw image holds each pixel's bottom-right corner, as the reference's.
                if (options_.wantRaw) out.SetRaw(x - 1, y - 1, below[x].r, below[x].g, below[x].b);
                if (options_.wantMask) out.SetMask(x - 1, y - 1, missed);
            }
            if (keep) out.RowDone(y - 1, colours);
        }
    }

  private:
    [[gnu::noinline]] void Refine(int x, int y, const Sample& p0, const Sample& p2,
                                  const Sample& p6, const Sample& p8, Pixel* pixel,
                                  ThreadContext& tc) const {
        int ids[4];
        int idCount = 0;
        switch (options_.antialias) {
            case AntialiasMode::Adaptive: {
                Cache cache;
                Adaptive(x, y, x, y, 1.0, p0, p2, p6, p8, 4, &cache, pixel, tc);
                break;
            }
            case AntialiasMode::SemiAdaptive:
                if (BigChange(4, p0, p2, p6, p8, ids, &idCount))
                    Fixed(x, y, ids, idCount, p0, p2, p6, p8, pixel, tc);
                else
                    Average(p0, p2, p6, p8, 4, pixel);
                break;
            case AntialiasMode::Fixed:
                Fixed(x, y, nullptr, 0, p0, p2, p6, p8, pixel, tc);
                break;
        }
    }

    static constexpr int kMaxInterior = 7;  // 2^3 - 1
    struct Cache {
        Sample sample[kMaxInterior][kMaxInterior];
        bool done[kMaxInterior][kMaxInterior] = {};
    };

    static void Store(const Pixel& pixel, float* rgb, float* missed) {
        for (int c = 0; c < 3; ++c) rgb[c] = static_cast<float>(pixel.color[c]);
        *missed = static_cast<float>(pixel.missed);
    }

    static void Add(const Sample& s, double weight, Pixel* pixel) {
        pixel->color += s.color * weight;
        if (s.prim < 0) pixel->missed += weight;
    }

    static void Average(const Sample& a, const Sample& b, const Sample& c, const Sample& d,
                        int weight, Pixel* pixel) {
        for (const Sample* s : {&a, &b, &c, &d}) Add(*s, 1.0 / weight, pixel);
    }

    bool BigChange(int weight, const Sample& p0, const Sample& p2, const Sample& p6,
                   const Sample& p8, int* ids, int* idCount) const {
        if (weight >= 4 * divisions_ * divisions_) return false;
        const Sample* s[4] = {&p0, &p2, &p6, &p8};
        bool change = false;
        for (int i = 0; i < 3 && !change; ++i)
            for (int j = i + 1; j < 4 && !change; ++j) {
                Rgb d = s[i]->color - s[j]->color;
                if (contrast_) d /= s[i]->color + s[j]->color + Rgb(kRoundoff);
                change = glm::dot(d, d) > threshold_;
            }
        if (!change) return false;
        *idCount = 0;
        for (int i = 0; i < 4; ++i) {
            bool seen = false;
            for (int j = 0; j < i; ++j) seen = seen || s[j]->prim == s[i]->prim;
            if (!seen) ids[(*idCount)++] = s[i]->prim;
        }
        return true;
    }

    // A sub-sample of the adaptive refinement: interior lattice points are cached per pixel;
    // points on the pixel's edges are traced again (as the reference does).
    Sample SubSample(double xr, double yr, double px, double py, double delta, const int* ids,
                     int idCount, Cache* cache, ThreadContext& tc) const {
        int i = static_cast<int>(std::lround(divisions_ * (xr - px)));
        int j = static_cast<int>(std::lround(divisions_ * (yr - py)));
        if (i == 0 || i == divisions_ || j == 0 || j == divisions_)
            return At(px, py, delta, ids, idCount, tc);
        --i;
        --j;
        if (!cache->done[i][j]) {
            cache->sample[i][j] = At(px, py, delta, ids, idCount, tc);
            cache->done[i][j] = true;
        }
        return cache->sample[i][j];
    }

    void Adaptive(double xr, double yr, double x, double y, double delta, const Sample& p0,
                  const Sample& p2, const Sample& p6, const Sample& p8, int weight, Cache* cache,
                  Pixel* pixel, ThreadContext& tc) const {
        int ids[4];
        int idCount = 0;
        if (!BigChange(weight, p0, p2, p6, p8, ids, &idCount)) {
            Average(p0, p2, p6, p8, weight, pixel);
            return;
        }
        const double half = delta * 0.5;
        const double x0 = x - half, y0 = y - half;
        const Sample p1 = SubSample(xr, yr, x0, y - delta, half, ids, idCount, cache, tc);
        const Sample p3 = SubSample(xr, yr, x - delta, y0, half, ids, idCount, cache, tc);
        const Sample p4 = SubSample(xr, yr, x0, y0, half, ids, idCount, cache, tc);
        Adaptive(xr, yr, x0, y0, half, p0, p1, p3, p4, weight * 4, cache, pixel, tc);
        const Sample p5 = SubSample(xr, yr, x, y0, half, ids, idCount, cache, tc);
        Adaptive(xr, yr, x, y0, half, p1, p2, p4, p5, weight * 4, cache, pixel, tc);
        const Sample p7 = SubSample(xr, yr, x0, y, half, ids, idCount, cache, tc);
        Adaptive(xr, yr, x0, y, half, p3, p4, p6, p7, weight * 4, cache, pixel, tc);
        Adaptive(xr, yr, x, y, half, p4, p5, p7, p8, weight * 4, cache, pixel, tc);
    }

    // A (2^p)^2 grid of cell-centre rays averaged with the 4 corners.
    void Fixed(int x, int y, const int* ids, int idCount, const Sample& p0, const Sample& p2,
               const Sample& p6, const Sample& p8, Pixel* pixel, ThreadContext& tc) const {
        const int weight = divisions_ * divisions_ + 4;
        Average(p0, p2, p6, p8, weight, pixel);
        const double delta = 1.0 / divisions_;
        const double half = 0.5 * delta;
        for (int i = 0; i < divisions_; ++i)
            for (int j = 0; j < divisions_; ++j)
                Add(At(x - half - i * delta, y - half - j * delta, half, ids, idCount, tc),
                    1.0 / weight, pixel);
    }

    const Tracer& tracer_;
    const CameraModel& camera_;
    const RenderOptions& options_;
    EyeCoverage coverage_;
    int divisions_;
    double threshold_;
    bool contrast_;
    bool serpentine_;  // the corners are walked as the reference walks them (CornerRows)
    bool backgroundIsFinal_;
    float backgroundPixel_[3];
    float backgroundMissed_;
};

std::string NotEnoughMemory(int width, int height, double bytes) {
    char message[160];
    std::snprintf(message, sizeof message, "not enough memory for a %dx%d image: it needs %.1f GB",
                  width, height, bytes / 1e9);
    return message;
}

// One render's bands and their scheduling on TBB's threads. Pixel row y (1-based) is resolved
// from corner rows y - 1 and y; a band (kBandRows pixel rows) traces its inner corner rows into
// a buffer of its thread and takes the rows on its edges from the band edges, traced first. Only
// the edges and one band per thread are ever held, not the full corner grid (16 B per pixel:
// 16 MB at 1024x1024, 1 GB at 8192x8192).
class BandRender {
  public:
    BandRender(const Tracer& tracer, const CameraModel& camera, const RenderOptions& options,
               const std::function<void(double)>& progress, const ByteRowSink& rows)
        : tracer_(tracer),
          options_(options),
          progress_(progress),
          sampler_(tracer, camera, options),
          bands_((options.height + kBandRows - 1) / kBandRows),
          keepFrom_(options.rowCount > 0 ? options.firstRow : 0),
          kept_(options.rowCount > 0 ? options.rowCount : options.height),
          firstBand_(keepFrom_ / kBandRows),
          endBand_((keepFrom_ + kept_ + kBandRows - 1) / kBandRows),
          slots_(tbb::this_task_arena::max_concurrency()),
          nextBand_(firstBand_) {
        if (options.bytePixels && rows && options.rowCount > 0)
            throw std::invalid_argument("RenderImage: a row sink takes whole images only");
        const int bandRows =
            std::min(endBand_ * kBandRows, options.height) - firstBand_ * kBandRows;
        totalRows_ = (bandRows + 1) + bandRows;  // corner rows traced, pixel rows resolved
        FilmLayout layout;
        layout.width = options.width;
        layout.firstRow = keepFrom_;
        layout.rows = kept_;
        layout.bytePixels = options.bytePixels;
        layout.raw = options.wantRaw;
        layout.mask = options.wantMask;
        // All corner rows live in one uninitialised block, large enough for transparent huge
        // pages and first touched by the tasks that trace them (a vector per row faults page
        // by page): the band edges, then kBandRows inner rows per thread slot.
        const size_t cornerCount =
            static_cast<size_t>(bands_ + 1 + slots_ * kBandRows) * (options.width + 1);
        try {
            corners_.resize(cornerCount);
            film_.emplace(layout, bands_, rows);
        } catch (const std::bad_alloc&) {
            throw std::runtime_error(
                NotEnoughMemory(options.width, options.height,
                                cornerCount * sizeof(StoredSample) + layout.Bytes()));
        }
    }

    // The band edges. Each task is a fixed run of them (the simple partitioner splits the same
    // way for any thread count), so what carries from sample to sample (the shadow cache)
    // depends on the image alone.
    void TraceEdges() {
        tbb::parallel_for(tbb::blocked_range<int>(firstBand_, endBand_ + 1, 1),
                          tsan::TbbBody([&](const tbb::blocked_range<int>& r) {
                              ThreadContext& local = StartTask();
                              for (int e = r.begin(); e < r.end(); ++e) {
                                  const int y = EdgeRow(e);
                                  sampler_.CornerRows(y, y + 1, Edge(e), local);
                              }
                              Report(r.end() - r.begin());
                          }),
                          tbb::simple_partitioner());
    }

    // The bands, taken in image order, each starting its run of samples afresh (StartRun), so
    // what a band computes depends on the image alone, whichever thread takes it; rows for a
    // sink then leave about as fast as they are resolved.
    void ResolveBands() {
        tbb::parallel_for(
            tbb::blocked_range<int>(0, slots_, 1),
            tsan::TbbBody([&](const tbb::blocked_range<int>&) { ResolveSomeBands(); }),
            tbb::simple_partitioner());
    }

    RenderResult Result() {
        RenderResult result;
        static_cast<FilmPictures&>(result) = film_->TakePictures();
        contexts_.combine_each([&](const ThreadContext& c) { result.stats.Add(c.stats); });
        return result;
    }

  private:
    // One thread's share of ResolveBands: bands until none is left.
    void ResolveSomeBands() {
        const int slot = tbb::this_task_arena::current_thread_index();
        StoredSample* inner =
            &corners_[static_cast<size_t>(bands_ + 1 + slot * kBandRows) * (options_.width + 1)];
        // Rows that the film quantises, or does not keep (what a band carries from pixel to
        // pixel must be the whole render's, so the rows of bands outside the kept ones are
        // resolved too), are resolved into this buffer.
        std::vector<float> scratch(static_cast<size_t>(options_.width) * 3);
        bool scratchIsBackground = false;
        // A failure elsewhere (a sink that cannot write) cancels the loop: stop taking bands.
        for (int b;
             !tbb::is_current_task_group_canceling() && (b = nextBand_.fetch_add(1)) < endBand_;) {
            ThreadContext& local = StartTask();
            const int top = EdgeRow(b), bottom = EdgeRow(b + 1);
            sampler_.CornerRows(top + 1, bottom, inner, local);
            Film::Band out = film_->StartBand(b, top, bottom);
            sampler_.ResolveBand(top, bottom, Edge(b), Edge(b + 1), inner, out, scratch.data(),
                                 &scratchIsBackground, local);
            Report(2 * (bottom - top) - 1);
            film_->BandDone(std::move(out));
        }
    }

    ThreadContext& StartTask() {
        tracer_.PrepareThread();
        ThreadContext& local = contexts_.local();
        tracer_.StartRun(local);
        return local;
    }

    // Band b's edges are corner rows b * kBandRows and min((b + 1) * kBandRows, height).
    int EdgeRow(int edge) const { return std::min(edge * kBandRows, options_.height); }
    StoredSample* Edge(int edge) {
        return &corners_[static_cast<size_t>(edge) * (options_.width + 1)];
    }

    void Report(int rows) {
        const int done = rowsDone_.fetch_add(rows) + rows;
        if (progress_) progress_(static_cast<double>(done) / totalRows_);
    }

    const Tracer& tracer_;
    const RenderOptions& options_;
    const std::function<void(double)>& progress_;
    PixelSampler sampler_;
    // The image's bands; the rows kept, and the bands [firstBand_, endBand_) that hold them.
    const int bands_, keepFrom_, kept_, firstBand_, endBand_;
    const int slots_;  // thread slots, one band's inner corner rows each
    int totalRows_;
    std::vector<StoredSample, UninitializedAllocator<StoredSample>> corners_;
    std::optional<Film> film_;
    tbb::combinable<ThreadContext> contexts_;
    std::atomic<int> rowsDone_{0};
    std::atomic<int> nextBand_;
};

}  // namespace

RenderResult RenderImage(const Tracer& tracer, const CameraModel& camera,
                         const RenderOptions& options, const std::function<void(double)>& progress,
                         const ByteRowSink& rows) {
    BandRender render(tracer, camera, options, progress, rows);
    render.TraceEdges();
    render.ResolveBands();
    return render.Result();
}

}  // namespace sfft
