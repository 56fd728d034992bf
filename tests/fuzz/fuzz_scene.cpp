// libFuzzer target for the scene readers and the scene builder. Compiled once per language
// (SFFTRACE_FUZZ_FORMAT: 0 SFF, 1 NFF, 2 SCN), so that each target's corpus and dictionary hold
// that language's text as it is, and once more (3) to render SFF scenes.
//
// For every input: read it; an InputError (a malformed scene, reported with its file and line)
// is an expected outcome. A scene that reads is built into render primitives, exactly and, when
// it has patches, tessellated; an InputError there is expected too. A scene that reads is also
// written as SFF, and what the writer writes must read back: the writer promises rtrace-readable
// SFF that the reader reads to the same scene. The render target instead renders the scene at
// 16x16 (one thread, 4 levels deep, light and texture sample counts capped so that every input
// stays quick) and requires every pixel to be finite. Anything else (a crash, a sanitizer
// report, an exception other than InputError, a non-finite pixel, a hang, unbounded memory) is
// a failure.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "nff/nff_reader.h"
#include "render/render_scene.h"
#if SFFTRACE_FUZZ_FORMAT == 3
#include <tbb/global_control.h>

#include <algorithm>

#include "embree/embree_scene.h"
#include "render/sampler.h"
#include "texture/texture.h"
#endif
#include "scn/scn_reader.h"
#include "sff/reader.h"
#include "sff/writer.h"

#ifndef SFFTRACE_FUZZ_FORMAT
#error "define SFFTRACE_FUZZ_FORMAT: 0 SFF, 1 NFF, 2 SCN, 3 SFF rendered"
#endif
#ifndef SFFTRACE_FUZZ_DATA_DIR
#define SFFTRACE_FUZZ_DATA_DIR ""
#endif

namespace {

// Where relative data files (fonts, encodings) are looked up first: the test data folder, so
// inputs may name test.ppf and test.ppe.
const std::string kDataDir = SFFTRACE_FUZZ_DATA_DIR;

sfft::Scene Read(std::string text, sfft::Warnings* warnings) {
    switch (SFFTRACE_FUZZ_FORMAT) {
        case 1:
            return sfft::ReadNffText("fuzz.nff", std::move(text), warnings);
        case 2:
            return sfft::ReadScnText("fuzz.scn", std::move(text), kDataDir, warnings);
        default:
            return sfft::ReadSffText("fuzz.sff", std::move(text), kDataDir, sfft::ReaderOptions{},
                                     warnings);
    }
}

#if SFFTRACE_FUZZ_FORMAT != 3
void Build(const sfft::Scene& scene) {
    sfft::Warnings warnings;
    sfft::BuildOptions options;
    try {
        sfft::BuildRenderScene(scene, options, &warnings);
    } catch (const sfft::InputError&) {
        return;
    }
    bool patches = false;
    for (const sfft::Object& o : scene.objects)
        patches = patches || o.kind == sfft::ObjectKind::Patch;
    if (!patches) return;
    options.patchRate = 3;
    try {
        sfft::BuildRenderScene(scene, options, &warnings);
    } catch (const sfft::InputError&) {
    }
}

// The writer's output reads back, or the writer refuses the scene with an InputError.
void RoundTrip(const sfft::Scene& scene) {
    std::ostringstream out;
    try {
        sfft::WriteSff(scene, out);
    } catch (const sfft::InputError&) {
        return;
    }
    sfft::Warnings warnings;
    try {
        sfft::ReadSffText("written.sff", out.str(), kDataDir, sfft::ReaderOptions{}, &warnings);
    } catch (const sfft::InputError& e) {
        std::fprintf(stderr, "the SFF writer wrote a scene that does not read back: %s\n%s\n",
                     e.what(), out.str().c_str());
        std::abort();
    }
}
#endif

#if SFFTRACE_FUZZ_FORMAT == 3
// Renders the scene small; every pixel must be finite.
void Render(sfft::Scene scene) {
    using namespace sfft;
    // Keep each input quick: area lights of at most 3 samples a side, fBm of at most 8 octaves.
    for (Light& l : scene.lights) {
        l.samples = std::min(l.samples, 3);
        l.samples1 = std::min(l.samples1, 3);
        l.samples2 = std::min(l.samples2, 3);
    }
    for (Texture& t : scene.textures) {
        const size_t octaves = t.type == TextureType::Fbm       ? 5
                               : t.type == TextureType::FbmBump ? 4
                                                                : 0;
        if (octaves && t.params.size() > octaves)
            t.params[octaves] = std::min(t.params[octaves], 8.0);
    }
    Warnings warnings;
    RenderOptions options;
    options.width = options.height = 16;
    options.shadingLevels = 4;
    options.threads = 1;
    try {
        const RenderScene rs = BuildRenderScene(scene, BuildOptions{}, &warnings);
        const TextureSet textures(scene);
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        const EmbreeScene embree(rs);
        const CameraModel camera(rs.camera, options.width, options.height);
        const Tracer tracer(rs, embree, &textures, options, camera);
        const RenderResult result = RenderImage(tracer, camera, options);
        if (result.nonFinite.count > 0) {
            std::fprintf(stderr, "%llu pixels are NaN or infinite, the first at %d,%d\n",
                         static_cast<unsigned long long>(result.nonFinite.count),
                         result.nonFinite.x, result.nonFinite.y);
            std::abort();
        }
    } catch (const InputError&) {
    }
}
#endif

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    sfft::Warnings warnings;
    sfft::Scene scene;
    try {
        scene = Read(std::string(reinterpret_cast<const char*>(data), size), &warnings);
    } catch (const sfft::InputError&) {
        return 0;
    }
#if SFFTRACE_FUZZ_FORMAT == 3
    Render(std::move(scene));
#else
    Build(scene);
    RoundTrip(scene);
#endif
    return 0;
}
