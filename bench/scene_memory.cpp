// Where the memory of a large scene goes: reads an SFF scene as sfftrace does, phase by phase
// (the file's text, the reader's Scene, the builder's RenderScene, the Embree scene), and
// prints one JSON object with, for each phase, the peak and the lasting growth of the resident
// set, and the bytes each container of the Scene and RenderScene holds (size and capacity),
// per primitive. bench/scaling.py runs it on the generated scenes.
//
//   build/bench/scene_memory /tmp/spheres_1e6.sff
//
// Peaks come from /proc/self/status (VmHWM), reset before each phase through
// /proc/self/clear_refs; heap figures from mallinfo2. Container bytes are estimated as glibc
// allocates them: a chunk of the requested size plus 8, rounded up to 16, at least 32.
#include <malloc.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "embree/embree_scene.h"
#include "render/render_scene.h"
#include "sff/reader.h"
#include "util/text_file.h"

namespace {

using namespace sfft;

double StatusKiB(const char* key) {
    std::ifstream in("/proc/self/status");
    std::string line;
    const std::string prefix = std::string(key) + ":";
    while (std::getline(in, line))
        if (line.compare(0, prefix.size(), prefix) == 0)
            return std::stod(line.substr(prefix.size()));
    return 0.0;
}

double RssBytes() {
    return StatusKiB("VmRSS") * 1024.0;
}
double PeakBytes() {
    return StatusKiB("VmHWM") * 1024.0;
}
bool ResetPeak() {
    std::ofstream out("/proc/self/clear_refs");
    out << "5";
    out.flush();
    return static_cast<bool>(out);
}
double HeapBytes() {
    const struct mallinfo2 m = mallinfo2();
    return static_cast<double>(m.uordblks + m.hblkhd);
}

// What glibc hands out for a request of n bytes (small chunks; large ones are mmapped pages).
double Chunk(size_t n) {
    if (n == 0) return 0.0;
    if (n >= 128 * 1024) return static_cast<double>((n + 16 + 4095) / 4096 * 4096);
    const size_t c = (n + 8 + 15) / 16 * 16;
    return static_cast<double>(c < 32 ? 32 : c);
}

// Heap bytes behind a std::string (none while it fits the small-string buffer).
double StringHeap(const std::string& s) {
    return s.capacity() > 15 ? Chunk(s.capacity() + 1) : 0.0;
}

struct Tally {
    double used = 0.0;      // size() * sizeof(T), or the string's length
    double reserved = 0.0;  // what the allocations hold (capacity, chunk rounding)
    double count = 0.0;     // allocations
};

class Report {
  public:
    template <class T>
    void Vector(const std::string& name, const std::vector<T>& v) {
        Tally& t = tallies_[name];
        t.used += static_cast<double>(v.size() * sizeof(T));
        t.reserved += Chunk(v.capacity() * sizeof(T));
        t.count += v.capacity() > 0;
    }
    void String(const std::string& name, const std::string& s) {
        if (s.capacity() <= 15) return;
        Tally& t = tallies_[name];
        t.used += static_cast<double>(s.size() + 1);
        t.reserved += StringHeap(s);
        t.count += 1;
    }
    std::string Json(double primitives) const {
        std::ostringstream out;
        out << "{";
        bool first = true;
        for (const auto& [name, t] : tallies_) {
            char buf[512];
            std::snprintf(buf, sizeof buf,
                          "%s\n   \"%s\": {\"used\": %.0f, \"reserved\": %.0f, \"allocations\": "
                          "%.0f, \"reserved_per_prim\": %.2f}",
                          first ? "" : ",", name.c_str(), t.used, t.reserved, t.count,
                          primitives > 0 ? t.reserved / primitives : 0.0);
            out << buf;
            first = false;
        }
        out << "}";
        return out.str();
    }
    double Reserved() const {
        double sum = 0.0;
        for (const auto& entry : tallies_) sum += entry.second.reserved;
        return sum;
    }

  private:
    std::map<std::string, Tally> tallies_;
};

// A location's file name is shared by the whole file: count it once, at its first sighting.
void TallyLoc(Report& r, const std::string& name, const FileLoc& loc) {
    static const std::string* counted = nullptr;
    if (!loc.name || loc.name.get() == counted) return;
    counted = loc.name.get();
    r.String(name + ".file (shared std::string)", *loc.name);
}

Report SceneReport(const Scene& scene) {
    Report r;
    r.Vector("Scene.objects (Object)", scene.objects);
    r.Vector("Scene.roots", scene.roots);
    for (const Object& o : scene.objects) {
        TallyLoc(r, "Object.loc", o.loc);
        r.Vector("Object.transformLocs", o.transformLocs);
        r.Vector("Object.textures", o.textures);
        if (const auto* p = std::get_if<PolygonBlock>(&o.shape)) {
            r.Vector("PolygonBlock.vertices (dvec3)", p->vertices);
            r.Vector("PolygonBlock.polygons (vector<int>)", p->polygons);
            for (const auto& polygon : p->polygons)
                r.Vector("PolygonBlock.polygons[i] (int indices)", polygon);
            r.Vector("PolygonBlock.polygonLocs (FileLoc)", p->polygonLocs);
            for (const FileLoc& loc : p->polygonLocs)
                TallyLoc(r, "PolygonBlock.polygonLocs[i]", loc);
        } else if (const auto* t = std::get_if<TriangleBlock>(&o.shape)) {
            r.Vector("TriangleBlock.triangles (TriangleRecord)", t->triangles);
            for (const TriangleRecord& rec : t->triangles)
                TallyLoc(r, "TriangleRecord.loc", rec.loc);
        } else if (const auto* pb = std::get_if<PatchBlock>(&o.shape)) {
            r.Vector("PatchBlock.vertices", pb->vertices);
            r.Vector("PatchBlock.patches", pb->patches);
            r.Vector("PatchBlock.patchLocs", pb->patchLocs);
        }
    }
    return r;
}

Report RenderReport(const RenderScene& rs) {
    Report r;
    r.Vector("prims (Prim)", rs.prims);
    r.Vector("spheres", rs.spheres);
    r.Vector("spherePrim", rs.spherePrim);
    r.Vector("cones", rs.cones);
    r.Vector("conePrim", rs.conePrim);
    r.Vector("boxes", rs.boxes);
    r.Vector("boxPrim", rs.boxPrim);
    r.Vector("complexPrims", rs.complexPrims);
    r.Vector("polygonNormals (dvec3)", rs.polygonNormals);
    r.Vector("polygonTriangles", rs.polygonTriangles);
    r.Vector("smoothTriangles", rs.smoothTriangles);
    r.Vector("polygonMesh.vertices (vec3)", rs.polygonMesh.vertices);
    r.Vector("polygonMesh.indices", rs.polygonMesh.indices);
    r.Vector("polygonMesh.prim", rs.polygonMesh.prim);
    r.Vector("triangleMesh.vertices (vec3)", rs.triangleMesh.vertices);
    r.Vector("triangleMesh.indices", rs.triangleMesh.indices);
    r.Vector("triangleMesh.prim", rs.triangleMesh.prim);
    return r;
}

using Clock = std::chrono::steady_clock;

struct Phase {
    std::string name;
    double seconds, peakGrowth, lastingGrowth, heapGrowth;
};

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s SCENE.sff\n", argv[0]);
        return 2;
    }
    const std::string path = argv[1];
    std::vector<Phase> phases;
    const bool resettable = ResetPeak();
    double rss = RssBytes(), heap = HeapBytes();
    auto start = Clock::now();
    auto finish = [&](const std::string& name) {
        const double nowRss = RssBytes(), nowHeap = HeapBytes();
        phases.push_back({name, std::chrono::duration<double>(Clock::now() - start).count(),
                          PeakBytes() - rss, nowRss - rss, nowHeap - heap});
        ResetPeak();
        rss = RssBytes();
        heap = HeapBytes();
        start = Clock::now();
    };

    double fileBytes = 0.0;
    {
        const std::string text = ReadTextFile(path, FileLoc{}, "scene");
        fileBytes = static_cast<double>(text.size());
        finish("ReadTextFile (the text alone, then freed)");
    }
    finish("(freeing the text)");
    Warnings warnings;
    try {
        Scene scene = ReadSffFile(path, ReaderOptions{}, &warnings);
        finish("ReadSffFile (Scene)");
        RenderScene render = BuildRenderScene(scene, BuildOptions{}, &warnings);
        finish("BuildRenderScene (RenderScene)");
        auto embree = std::make_unique<EmbreeScene>(render);
        finish("EmbreeScene (BVH and buffers)");

        const double prims = static_cast<double>(render.prims.size());
        const Report sceneReport = SceneReport(scene), renderReport = RenderReport(render);
        std::printf(
            "{\"scene\": \"%s\", \"file_bytes\": %.0f, \"primitives\": %.0f, "
            "\"scene_objects\": %zu, \"peak_resettable\": %s,\n",
            path.c_str(), fileBytes, prims, scene.objects.size(), resettable ? "true" : "false");
        std::printf(
            " \"sizeof\": {\"Object\": %zu, \"FileLoc\": %zu, \"Shape\": %zu, "
            "\"optional<Mat4>\": %zu, \"PolygonBlock\": %zu, \"TriangleRecord\": %zu, "
            "\"Prim\": %zu, \"Sphere\": %zu, \"Cone\": %zu, \"SmoothTriangle\": %zu},\n",
            sizeof(Object), sizeof(FileLoc), sizeof(Shape), sizeof(std::optional<Mat4>),
            sizeof(PolygonBlock), sizeof(TriangleRecord), sizeof(Prim), sizeof(Sphere),
            sizeof(Cone), sizeof(SmoothTriangle));
        std::printf(" \"phases\": [");
        for (size_t i = 0; i < phases.size(); ++i) {
            const Phase& p = phases[i];
            std::printf(
                "%s\n   {\"phase\": \"%s\", \"seconds\": %.4f, \"peak_growth\": %.0f, "
                "\"lasting_growth\": %.0f, \"heap_growth\": %.0f}",
                i ? "," : "", p.name.c_str(), p.seconds, p.peakGrowth, p.lastingGrowth,
                p.heapGrowth);
        }
        std::printf("],\n \"scene_containers\": %s,\n \"scene_containers_total\": %.0f,\n",
                    sceneReport.Json(prims).c_str(), sceneReport.Reserved());
        std::printf(" \"render_containers\": %s,\n \"render_containers_total\": %.0f}\n",
                    renderReport.Json(prims).c_str(), renderReport.Reserved());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}
