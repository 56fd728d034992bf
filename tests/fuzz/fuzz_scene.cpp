// libFuzzer target for the scene readers and the scene builder. Compiled once per language
// (SFFTRACE_FUZZ_FORMAT: 0 SFF, 1 NFF, 2 SCN), so that each target's corpus and dictionary hold
// that language's text as it is.
//
// For every input: read it; an InputError (a malformed scene, reported with its file and line)
// is an expected outcome. A scene that reads is built into render primitives, exactly and, when
// it has patches, tessellated; an InputError there is expected too. A scene that reads is also
// written as SFF, and what the writer writes must read back: the writer promises rtrace-readable
// SFF that the reader reads to the same scene. Anything else (a crash, a sanitizer report, an
// exception other than InputError, a hang, unbounded memory) is a failure.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "nff/nff_reader.h"
#include "render/render_scene.h"
#include "scn/scn_reader.h"
#include "sff/reader.h"
#include "sff/writer.h"

#ifndef SFFTRACE_FUZZ_FORMAT
#error "define SFFTRACE_FUZZ_FORMAT: 0 SFF, 1 NFF, 2 SCN"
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

void Build(const sfft::Scene& scene) {
    sfft::Warnings warnings;
    sfft::BuildOptions options;
    try {
        sfft::BuildRenderScene(scene, options, &warnings);
    } catch (const sfft::InputError&) {
        return;
    }
    bool patches = false;
    for (const sfft::Object& o : scene.objects) patches = patches || o.kind == sfft::ObjectKind::Patch;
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

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    sfft::Warnings warnings;
    sfft::Scene scene;
    try {
        scene = Read(std::string(reinterpret_cast<const char*>(data), size), &warnings);
    } catch (const sfft::InputError&) {
        return 0;
    }
    Build(scene);
    RoundTrip(scene);
    return 0;
}
