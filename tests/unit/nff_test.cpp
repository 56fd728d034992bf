#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <sstream>

#include "embree/embree_scene.h"
#include "nff/nff_reader.h"
#include "render/sampler.h"
#include "sff/reader.h"
#include "texture/texture.h"

namespace sfft {
namespace {

namespace fs = std::filesystem;

// tests/unit/nff_test.cpp -> the repository root.
const fs::path kRepo = fs::path(__FILE__).parent_path().parent_path().parent_path();

// The SPD scenes: $SFFTRACE_SHARED/spd, else ../shared/spd beside the repository.
fs::path SpdDir() {
    const char* env = std::getenv("SFFTRACE_SHARED");
    return (env ? fs::path(env) : kRepo / ".." / "shared") / "spd";
}

#define SKIP_WITHOUT_SPD()                                             \
    if (!fs::is_directory(SpdDir() / "1"))                             \
    GTEST_SKIP() << "SPD scenes not found under " << SpdDir().string() \
                 << " (set SFFTRACE_SHARED to the shared directory)"

const char* kView = "v from 0 0 10 at 0 0 0 up 0 1 0 angle 60\n";

Scene Read(const std::string& text, Warnings* warnings = nullptr) {
    Warnings local;
    return ReadNffText("t.nff", text, warnings ? warnings : &local);
}

std::string ErrorOf(const std::string& text) {
    try {
        Read(text);
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

// ---- Entities -----------------------------------------------------------------------------

TEST(NffReader, ViewHalvesTheAngleAndKeepsUpAsWritten) {
    const Scene s = Read(
        "v\nfrom 1 2 3\nat 0 0 0\nup 0.2 1 0\nangle 45\nhither 0.01\nresolution 512 256\n"
        "s 0 0 0 1\n");
    EXPECT_EQ(s.file, "t.nff");
    EXPECT_EQ(s.camera.eye, Vec3(1, 2, 3));
    EXPECT_EQ(s.camera.look, Vec3(0, 0, 0));
    EXPECT_EQ(s.camera.up, Vec3(0.2, 1, 0));  // not orthogonalised
    EXPECT_EQ(s.camera.halfAngleX, 22.5);
    EXPECT_EQ(s.camera.halfAngleY, 22.5);
    EXPECT_EQ(s.camera.loc.line, 1);
}

TEST(NffReader, HitherAndResolutionAreOptional) {
    const Scene s = Read("v from 0 0 10 at 0 0 0 up 0 1 0 angle 90 resolution 64 64 s 0 0 0 1");
    EXPECT_EQ(s.camera.halfAngleY, 45.0);
    EXPECT_EQ(Read(std::string(kView) + "s 0 0 0 1").camera.halfAngleX, 30.0);
}

TEST(NffReader, LastViewAndBackgroundWinWithAWarning) {
    Warnings w;
    const Scene s = Read(std::string("b 0.1 0.2 0.3\n") + kView + "f 1 1 1 1 0 1 0 1 s 0 0 0 1\n" +
                             "b 0 0 1\nv from 5 0 0 at 0 0 0 up 0 0 1 angle 30\n",
                         &w);
    EXPECT_EQ(s.camera.eye, Vec3(5, 0, 0));
    EXPECT_EQ(s.camera.loc.line, 5);
    EXPECT_EQ(s.background, Rgb(0, 0, 1));
    ASSERT_EQ(w.All().size(), 2u);
    EXPECT_EQ(w.All()[0],
              "t.nff:4: warning: this background (b) replaces the one at line 1 "
              "(the last one is used)");
}

TEST(NffReader, BackgroundDefaultsToBlackAndAmbientIsZero) {
    const Scene s = Read(std::string(kView) + "s 0 0 0 1");
    EXPECT_EQ(s.background, Rgb(0.0));
    EXPECT_EQ(s.ambient, Rgb(0.0));
    EXPECT_EQ(Read(std::string(kView) + "b 0.078 0.361 0.753 s 0 0 0 1").background,
              Rgb(0.078, 0.361, 0.753));
}

TEST(NffReader, LightsAreWhitePointLightsInReverseOrder) {
    const Scene s = Read(std::string(kView) + "l 1 2 3\ns 0 0 0 1\nl 4 5 6 0.5 -0.25 1\n");
    ASSERT_EQ(s.lights.size(), 2u);
    const Light& colour = s.lights[0];  // the last in the file comes first, as in X.sff
    EXPECT_EQ(colour.type, LightType::Point);
    EXPECT_EQ(colour.position, Vec3(4, 5, 6));
    EXPECT_EQ(colour.brightness, Rgb(0.5, 0.25, 1));
    EXPECT_EQ(colour.attenuated, (std::array<bool, 3>{true, false, true}));
    EXPECT_EQ(colour.loc.line, 4);
    EXPECT_EQ(s.lights[1].position, Vec3(1, 2, 3));
    EXPECT_EQ(s.lights[1].brightness, Rgb(1.0));
}

TEST(NffReader, FillBecomesATypeOneSurface) {
    const Scene s = Read(std::string(kView) + "f 1 0.75 0.33 0.8 0.97 100000 0.99 0\ns 0 0 0 1\n" +
                         "f 0.5 0.5 0.5 0.6 0.4 2 0.9 1.5\ns 0 0 0 1\n");
    ASSERT_EQ(s.surfaces.size(), 2u);
    const Surface& a = s.surfaces[0];
    EXPECT_EQ(a.type, 1);
    EXPECT_EQ(a.loc.line, 2);
    EXPECT_EQ(a.written, (std::vector<double>{1, 0.75, 0.33, 0.8, 0.8, 0.8, 0.97, 0.97, 0.97, 100,
                                              0, 0.99, 0.99, 0.99}));
    EXPECT_EQ(a.color, Rgb(1, 0.75, 0.33));
    EXPECT_EQ(a.diffuse, Rgb(0.8));
    EXPECT_EQ(a.specular, Rgb(0.95));  // clamped to NEAR_ONE as rtrace does
    EXPECT_EQ(a.transparent, Rgb(0.95));
    EXPECT_EQ(a.phong, 100.0);  // the writer caps the exponent
    EXPECT_EQ(a.metalness, Rgb(0.0));
    EXPECT_EQ(a.diffuseFactor, Rgb(1.0));
    EXPECT_FALSE(a.emitter || a.noshadow);
    EXPECT_EQ(s.surfaces[1].phong, 3.0);  // raised to 3, as rtrace does
    // Objects in reverse order: the second sphere (surface 2, ior 1.5) comes first.
    EXPECT_EQ(s.objects[0].surface, 1);
    EXPECT_EQ(s.objects[0].refraction, 1.5);
    EXPECT_EQ(s.objects[1].surface, 0);
    EXPECT_EQ(s.objects[1].refraction, 1.0);  // ior 0 becomes 1
}

TEST(NffReader, EveryFillIsANewSurface) {
    const Scene s = Read(std::string(kView) + "f 1 1 1 1 0 1 0 1\nf 1 1 1 1 0 1 0 1\ns 0 0 0 1");
    EXPECT_EQ(s.surfaces.size(), 2u);
    EXPECT_EQ(s.objects[0].surface, 1);
}

TEST(NffReader, ObjectBeforeAnyFillGetsMatteWhite) {
    Warnings w;
    const Scene s = Read(std::string(kView) + "s 0 0 0 1\n", &w);
    ASSERT_EQ(s.surfaces.size(), 1u);
    EXPECT_EQ(s.surfaces[0].written,
              (std::vector<double>{1, 1, 1, 1, 1, 1, 0, 0, 0, 100, 0, 0, 0, 0}));
    EXPECT_EQ(s.objects[0].surface, 0);
    ASSERT_EQ(w.All().size(), 1u);
    EXPECT_NE(w.All()[0].find("t.nff:2: warning: object before any fill"), std::string::npos);
}

TEST(NffReader, Sphere) {
    Warnings w;
    const Scene s = Read(std::string(kView) + "f 1 0 0 1 0 1 0 1\ns 1 -2 3 0.5\ns 0 0 0 -2\n", &w);
    ASSERT_EQ(s.objects.size(), 2u);
    const Object& o = s.objects[1];
    EXPECT_EQ(o.kind, ObjectKind::Sphere);
    EXPECT_EQ(o.loc.line, 3);
    EXPECT_EQ(std::get<SphereShape>(o.shape).center, Vec3(1, -2, 3));
    EXPECT_EQ(std::get<SphereShape>(o.shape).radius, 0.5);
    EXPECT_EQ(std::get<SphereShape>(s.objects[0].shape).radius, 2.0);  // two-sided, |r|
    ASSERT_EQ(w.All().size(), 1u);
    EXPECT_NE(w.All()[0].find("t.nff:4: warning: negative radius -2"), std::string::npos);
    EXPECT_EQ(s.roots, (std::vector<int>{0, 1}));
}

TEST(NffReader, ConeKeepsBaseFirstAndSwapsAWiderApex) {
    const Scene s =
        Read(std::string(kView) + "c 0 0 0 2 0 0 1 1\nc 0 0 0 1 0 1 0 3\nc 0 0 0 1 1 0 0 0\n");
    ASSERT_EQ(s.objects.size(), 3u);
    const ConeShape& truncated = std::get<ConeShape>(s.objects[2].shape);
    EXPECT_EQ(s.objects[2].kind, ObjectKind::Cone);
    EXPECT_EQ(truncated.base, Vec3(0, 0, 0));
    EXPECT_EQ(truncated.baseRadius, 2.0);
    EXPECT_EQ(truncated.apex, Vec3(0, 0, 1));
    EXPECT_EQ(truncated.apexRadius, 1.0);
    const ConeShape& swapped = std::get<ConeShape>(s.objects[1].shape);
    EXPECT_EQ(swapped.base, Vec3(0, 1, 0));
    EXPECT_EQ(swapped.baseRadius, 3.0);
    EXPECT_EQ(swapped.apex, Vec3(0, 0, 0));
    EXPECT_EQ(swapped.apexRadius, 1.0);
    EXPECT_EQ(std::get<ConeShape>(s.objects[0].shape).apexRadius, 1e-12);  // a true cone
}

TEST(NffReader, PolygonKeepsItsVerticesAsOneNGon) {
    const Scene s = Read(std::string(kView) + "p 5\n0 0 0\n2 0 0\n2 2 0\n1 1 0\n0 2 0\n");
    ASSERT_EQ(s.objects.size(), 1u);
    EXPECT_EQ(s.objects[0].kind, ObjectKind::Polygon);
    const PolygonBlock& b = std::get<PolygonBlock>(s.objects[0].shape);
    ASSERT_EQ(b.vertices.size(), 5u);
    EXPECT_EQ(b.vertices[3], Vec3(1, 1, 0));
    EXPECT_EQ(b.polygons, (std::vector<std::vector<int>>{{0, 1, 2, 3, 4}}));
    ASSERT_EQ(b.polygonLocs.size(), 1u);
    EXPECT_EQ(b.polygonLocs[0].line, 2);
}

TEST(NffReader, PolygonDropsRepeatedVerticesAsTheSpdLibraryDoes) {
    Warnings w;
    const Scene s = Read(std::string(kView) +
                             "f 1 1 1 1 0 1 0 1 p 5 0 0 0 1 0 0 1 0 0.0000001 1 1 0 0 0 0\n"
                             "p 3 0 0 0 1 0 0 1 0 0\n"
                             "s 0 0 0 1\n",
                         &w);
    ASSERT_EQ(s.objects.size(), 2u);  // the second polygon has only 2 distinct vertices
    const PolygonBlock& b = std::get<PolygonBlock>(s.objects[1].shape);
    EXPECT_EQ(b.vertices, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 1e-7}, {1, 1, 0}}));
    EXPECT_EQ(b.polygons[0].size(), 3u);
    ASSERT_EQ(w.All().size(), 1u);
    EXPECT_NE(w.All()[0].find("t.nff:3: warning: polygon (p) skipped"), std::string::npos);
}

TEST(NffReader, PatchTriangleKeepsNormalsAsWritten) {
    const Scene s = Read(std::string(kView) + "pp 3\n0 0 0 0 0 2\n1 0 0 0 0.5 3\n0 1 0 0 0 1\n");
    ASSERT_EQ(s.objects.size(), 1u);
    EXPECT_EQ(s.objects[0].kind, ObjectKind::Triangle);
    const TriangleBlock& b = std::get<TriangleBlock>(s.objects[0].shape);
    EXPECT_FALSE(b.perVertexSurfaces);
    ASSERT_EQ(b.triangles.size(), 1u);
    EXPECT_EQ(b.triangles[0].position[1], Vec3(1, 0, 0));
    EXPECT_EQ(b.triangles[0].normal[0], Vec3(0, 0, 2));
    EXPECT_EQ(b.triangles[0].normal[1], Vec3(0, 0.5, 3));
    EXPECT_EQ(b.triangles[0].loc.line, 2);
}

TEST(NffReader, LargerPatchIsAFanOfTriangleObjects) {
    const Scene s = Read(std::string(kView) +
                         "pp 5 0 0 0 0 0 1  1 0 0 0 0 1  2 1 0 0 0 1  1 2 0 0 0 1  0 1 0 0 0 1\n");
    ASSERT_EQ(s.objects.size(), 3u);
    // Reversed like every object: the last fan triangle (v0, v3, v4) comes first.
    const TriangleRecord& last = std::get<TriangleBlock>(s.objects[0].shape).triangles[0];
    EXPECT_EQ(last.position, (std::array<Vec3, 3>{Vec3(0, 0, 0), Vec3(1, 2, 0), Vec3(0, 1, 0)}));
    const TriangleRecord& first = std::get<TriangleBlock>(s.objects[2].shape).triangles[0];
    EXPECT_EQ(first.position, (std::array<Vec3, 3>{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 1, 0)}));
}

TEST(NffReader, TokensIgnoreLineBreaksCommentsAndCrlf) {
    const Scene s = Read(
        "# a scene\r\nv from 0 0 10 at 0 0 0 up 0 1 0\r\n angle 60 # comment\r\n"
        "f 1 1 1 1 0 1 0 1#glued\r\nc\r\n0 0 0 1\r\n0 0 1 1\r\ns\t+1e0 -0 1.11022e-16 .5\r\n");
    ASSERT_EQ(s.objects.size(), 2u);
    EXPECT_EQ(s.objects[0].loc.line, 8);
    EXPECT_EQ(std::get<SphereShape>(s.objects[0].shape).center, Vec3(1, 0, 1.11022e-16));
    EXPECT_EQ(s.objects[1].loc.line, 5);
    EXPECT_EQ(s.surfaces[0].loc.line, 4);
}

TEST(NffReader, EntityKeywordsAreCaseSensitive) {
    EXPECT_EQ(ErrorOf(std::string(kView) + "S 0 0 0 1"),
              "t.nff:2: unknown NFF entity 'S' (the entities are v, b, l, f, c, s, p and pp)");
}

// Numbers run on over line ends; an entity short of them reads on to the next keyword, and the
// error names the entity's line.
TEST(NffReader, EntityShortOfNumbersFailsAtItsOwnLine) {
    EXPECT_EQ(ErrorOf(std::string(kView) + "s 0 0 0\ns 0 2 0 1\n"),
              "t.nff:2: sphere (s) needs 4 numbers, line 2 has 3; reading on at line 3: bad OBJECT "
              "(SPHERE) Radius: expected a number, found 's'");
    EXPECT_EQ(ErrorOf(std::string(kView) + "p 3\n0 0 0\n1 0 0\ns 0 0 0 1\n"),
              "t.nff:2: polygon (p) needs 10 numbers, lines 2-4 have 7; reading on at line 5: bad "
              "OBJECT (POLYGON) VERTEX X: expected a number, found 's'");
    EXPECT_EQ(ErrorOf("v\nfrom 0 0\nat 0 0 0 up 0 1 0 angle 60\ns 0 0 0 1\n"),
              "t.nff:2: view (v) from needs 3 numbers, line 2 has 2; reading on at line 3: bad EYE "
              "POINT Z: expected a number, found 'at'");
    // A word on the line of the number before it, and the end of the file, stay where they are.
    EXPECT_EQ(ErrorOf(std::string(kView) + "c\n0 0 0 1\n0 1 x 1\n"),
              "t.nff:4: bad OBJECT (CONE) APEX Z: expected a number, found 'x'");
    EXPECT_EQ(ErrorOf(std::string(kView) + "s 0 0\n0\n"),
              "t.nff:3: unexpected end of file: expected OBJECT (SPHERE) Radius");
}

const std::string kEveryEntity = std::string("b 0.1 0.2 0.3\n") + kView +
                                 "l 1 2 3 0.5 0.5 0.5\nf 1 0 0 1 0.5 30 0 1\ns 0 0 0 1\n"
                                 "c 0 0 0 1 0 1 0 0.5\np 3 0 0 0 1 0 0 0 1 0\n"
                                 "pp 3 0 0 0 0 0 1 1 0 0 0 0 1 0 1 0 0 0 1\n";

// True when the text is read; a rejection must be an InputError that names a line of the text
// (or the one after its end, for a text that ends too soon).
bool ReadOrRejectedCleanly(const std::string& text) {
    try {
        Read(text);
        return true;
    } catch (const InputError& e) {
        const auto lines = std::count(text.begin(), text.end(), '\n');
        EXPECT_GT(e.Loc().line, 0) << e.what();
        EXPECT_LE(e.Loc().line, lines + 1) << e.what();
    }
    return false;
}

TEST(NffReader, EveryPrefixIsReadOrRejectedCleanly) {
    int read = 0;
    for (size_t n = 0; n <= kEveryEntity.size(); ++n)
        read += ReadOrRejectedCleanly(kEveryEntity.substr(0, n));
    EXPECT_GT(read, 0);
}

TEST(NffReader, CorruptedBytesAreReadOrRejectedCleanly) {
    std::mt19937 rng(1);
    const char bytes[] = "0123456789.-+eE#\n \t\rabcfilnpsv\0\xff";
    int read = 0;
    const int trials = 3000;
    for (int trial = 0; trial < trials; ++trial) {
        std::string text = kEveryEntity;
        for (int k = 0; k < 3; ++k) text[rng() % text.size()] = bytes[rng() % (sizeof bytes - 1)];
        read += ReadOrRejectedCleanly(text);
    }
    // Both outcomes occur: the corruption neither always breaks the file nor never does.
    EXPECT_GT(read, 0);
    EXPECT_LT(read, trials);
}

TEST(NffReader, ReadsAFile) {
    const fs::path path = fs::temp_directory_path() / "sfftrace_nff_test.nff";
    std::ofstream(path) << kView << "s 0 0 0 1\n";
    EXPECT_EQ(ReadNffFile(path.string(), nullptr).file, path.string());
    fs::remove(path);
    EXPECT_THROW(ReadNffFile((kRepo / "no-such-file.nff").string(), nullptr), InputError);
}

TEST(NffReader, LooksLikeNff) {
    EXPECT_TRUE(LooksLikeNff(std::string(kView)));
    EXPECT_TRUE(LooksLikeNff("# comment\nb 0 0 0\n"));
    EXPECT_TRUE(LooksLikeNff("pp 3\n"));
    EXPECT_FALSE(LooksLikeNff(""));
    EXPECT_FALSE(LooksLikeNff("View\n2.1 1.3 1.7\n"));  // SFF
    EXPECT_FALSE(LooksLikeNff("v 0 0 0\n"));
    EXPECT_FALSE(LooksLikeNff("s sphere\n"));
    EXPECT_FALSE(LooksLikeNff("eye 0 0 10\nlook 0 0 0\n"));  // SCN
}

// ---- Malformed files: tests/nff/cases.tsv names each file, its error line and message -----

TEST(NffMalformed, EachFileFailsWithItsMessageAndLine) {
    const fs::path dir = kRepo / "tests" / "nff";
    std::ifstream table(dir / "cases.tsv");
    ASSERT_TRUE(table) << "missing " << (dir / "cases.tsv").string();
    std::set<std::string> listed;
    std::string row;
    while (std::getline(table, row)) {
        if (row.empty() || row[0] == '#') continue;
        std::istringstream fields(row);
        std::string name, line, message;
        ASSERT_TRUE(std::getline(fields, name, '\t') && std::getline(fields, line, '\t') &&
                    std::getline(fields, message))
            << "bad row: " << row;
        listed.insert(name);
        const std::string path = (dir / name).string();
        SCOPED_TRACE(name);
        try {
            ReadNffFile(path, nullptr);
            ADD_FAILURE() << "no error";
        } catch (const InputError& e) {
            EXPECT_EQ(e.Loc().file(), path);
            EXPECT_EQ(e.Loc().line, std::stoi(line)) << e.what();
            EXPECT_NE(e.Message().find(message), std::string::npos) << e.what();
        }
    }
    std::set<std::string> files;
    for (const auto& entry : fs::directory_iterator(dir))
        if (entry.path().extension() == ".nff") files.insert(entry.path().filename().string());
    EXPECT_EQ(files, listed) << "every tests/nff/*.nff needs a row in cases.tsv";
    EXPECT_GE(files.size(), 20u);
}

// ---- SPD scenes: X.nff read directly equals the SPD's X.sff --------------------------------

// The .sff prints every number with %g (6 significant digits) and polygon and triangle data
// with |x| < 1e-10 as 0.
bool Near(double nff, double sff) {
    return std::fabs(nff - sff) <= 5e-6 * std::fabs(sff) + 1e-10;
}

// Collects the first difference between two scenes.
class SceneDiff {
  public:
    const std::string& First() const { return first_; }
    void Number(const std::string& what, double nff, double sff) {
        if (first_.empty() && !Near(nff, sff))
            first_ = what + ": " + std::to_string(nff) + " (nff) vs " + std::to_string(sff);
    }
    void Vector(const std::string& what, const Vec3& nff, const Vec3& sff) {
        for (int c = 0; c < 3; ++c) Number(what + "[" + std::to_string(c) + "]", nff[c], sff[c]);
    }
    void Same(const std::string& what, long nff, long sff) {
        if (first_.empty() && nff != sff)
            first_ = what + ": " + std::to_string(nff) + " (nff) vs " + std::to_string(sff);
    }

  private:
    std::string first_;
};

void DiffShapes(SceneDiff& d, const std::string& what, const Shape& nff, const Shape& sff) {
    d.Same(what + " shape", static_cast<long>(nff.index()), static_cast<long>(sff.index()));
    if (!d.First().empty()) return;
    if (const auto* a = std::get_if<SphereShape>(&nff)) {
        const auto& b = std::get<SphereShape>(sff);
        d.Vector(what + " center", a->center, b.center);
        d.Number(what + " radius", a->radius, b.radius);
    } else if (const auto* a = std::get_if<ConeShape>(&nff)) {
        const auto& b = std::get<ConeShape>(sff);
        d.Vector(what + " base", a->base, b.base);
        d.Number(what + " base radius", a->baseRadius, b.baseRadius);
        d.Vector(what + " apex", a->apex, b.apex);
        d.Number(what + " apex radius", a->apexRadius, b.apexRadius);
    } else if (const auto* a = std::get_if<PolygonBlock>(&nff)) {
        const auto& b = std::get<PolygonBlock>(sff);
        d.Same(what + " polygons", static_cast<long>(a->polygons.size()),
               static_cast<long>(b.polygons.size()));
        d.Same(what + " indices", a->polygons == b.polygons, 1);
        d.Same(what + " vertices", static_cast<long>(a->vertices.size()),
               static_cast<long>(b.vertices.size()));
        for (size_t i = 0; i < a->vertices.size() && d.First().empty(); ++i)
            d.Vector(what + " vertex " + std::to_string(i), a->vertices[i], b.vertices[i]);
    } else if (const auto* a = std::get_if<TriangleBlock>(&nff)) {
        const auto& b = std::get<TriangleBlock>(sff);
        d.Same(what + " per-vertex surfaces", a->perVertexSurfaces, b.perVertexSurfaces);
        d.Same(what + " triangles", static_cast<long>(a->triangles.size()),
               static_cast<long>(b.triangles.size()));
        for (size_t t = 0; t < a->triangles.size() && d.First().empty(); ++t)
            for (int i = 0; i < 3; ++i) {
                const std::string v = what + " vertex " + std::to_string(i);
                d.Vector(v + " position", a->triangles[t].position[i], b.triangles[t].position[i]);
                d.Vector(v + " normal", a->triangles[t].normal[i], b.triangles[t].normal[i]);
            }
    } else {
        d.Same(what + ": a kind NFF never makes", 1, 0);
    }
}

// The first difference between the scene read from X.nff and the one read from X.sff, or "".
std::string DiffScenes(const Scene& nff, const Scene& sff) {
    SceneDiff d;
    d.Vector("camera eye", nff.camera.eye, sff.camera.eye);
    d.Vector("camera look", nff.camera.look, sff.camera.look);
    d.Vector("camera up", nff.camera.up, sff.camera.up);
    d.Number("camera H", nff.camera.halfAngleX, sff.camera.halfAngleX);
    d.Number("camera V", nff.camera.halfAngleY, sff.camera.halfAngleY);
    d.Vector("background", nff.background, sff.background);
    d.Vector("ambient", nff.ambient, sff.ambient);

    d.Same("lights", static_cast<long>(nff.lights.size()), static_cast<long>(sff.lights.size()));
    for (size_t i = 0; i < nff.lights.size() && d.First().empty(); ++i) {
        const Light &a = nff.lights[i], &b = sff.lights[i];
        const std::string what = "light " + std::to_string(i);
        d.Same(what + " type", static_cast<long>(a.type), static_cast<long>(b.type));
        d.Vector(what + " position", a.position, b.position);
        d.Vector(what + " brightness", a.brightness, b.brightness);
        d.Same(what + " attenuation", a.attenuated == b.attenuated, 1);
    }

    d.Same("surfaces", static_cast<long>(nff.surfaces.size()),
           static_cast<long>(sff.surfaces.size()));
    for (size_t i = 0; i < nff.surfaces.size() && d.First().empty(); ++i) {
        const Surface &a = nff.surfaces[i], &b = sff.surfaces[i];
        const std::string what = "surface " + std::to_string(i);
        d.Same(what + " type", a.type, b.type);
        d.Same(what + " numbers", static_cast<long>(a.written.size()),
               static_cast<long>(b.written.size()));
        for (size_t k = 0; k < a.written.size() && d.First().empty(); ++k)
            d.Number(what + " number " + std::to_string(k), a.written[k], b.written[k]);
        d.Vector(what + " colour", a.color, b.color);
        d.Same(what + " emitter", a.emitter, b.emitter);
        d.Same(what + " noshadow", a.noshadow, b.noshadow);
        d.Vector(what + " diffuse", a.diffuse, b.diffuse);
        d.Vector(what + " specular", a.specular, b.specular);
        d.Vector(what + " transparent", a.transparent, b.transparent);
        d.Vector(what + " metalness", a.metalness, b.metalness);
        d.Vector(what + " diffuse factor", a.diffuseFactor, b.diffuseFactor);
        d.Number(what + " phong", a.phong, b.phong);
    }

    d.Same("objects", static_cast<long>(nff.objects.size()), static_cast<long>(sff.objects.size()));
    for (size_t i = 0; i < nff.objects.size() && d.First().empty(); ++i) {
        const Object &a = nff.objects[i], &b = sff.objects[i];
        const std::string what = "object " + std::to_string(i);
        d.Same(what + " kind", static_cast<long>(a.kind), static_cast<long>(b.kind));
        d.Same(what + " surface", a.surface, b.surface);
        d.Number(what + " refraction", a.refraction, b.refraction);
        d.Same(what + " parent", a.parent, b.parent);
        d.Same(what + " transform", a.transform.has_value(), b.transform.has_value());
        d.Same(what + " textures", static_cast<long>(a.textures.size()),
               static_cast<long>(b.textures.size()));
        DiffShapes(d, what, a.shape, b.shape);
    }
    d.Same("roots", nff.roots == sff.roots, 1);
    d.Same("textures", static_cast<long>(nff.textures.size()),
           static_cast<long>(sff.textures.size()));
    return d.First();
}

struct ScenePair {
    Scene nff, sff;
};

ScenePair ReadPair(const fs::path& nffPath) {
    Warnings w;
    ScenePair pair{
        ReadNffFile(nffPath.string(), &w),
        ReadSffFile(fs::path(nffPath).replace_extension(".sff").string(), ReaderOptions{}, &w)};
    EXPECT_EQ(w.All(), std::vector<std::string>{});
    return pair;
}

bool KnownDifference(const fs::path& nff) {
    return nff.stem() == "lattice" || nff.stem() == "sombrero";
}

// Every X.nff with an X.sff beside it in an SPD folder, lattice and sombrero aside.
std::vector<fs::path> MatchingSpdScenes(const std::string& folder) {
    std::vector<fs::path> scenes;
    for (const auto& entry : fs::directory_iterator(SpdDir() / folder))
        if (entry.path().extension() == ".nff" && !KnownDifference(entry.path()) &&
            fs::exists(fs::path(entry.path()).replace_extension(".sff")))
            scenes.push_back(entry.path());
    std::sort(scenes.begin(), scenes.end());
    EXPECT_FALSE(scenes.empty()) << "no SPD scene pairs in " << (SpdDir() / folder).string();
    return scenes;
}

void ExpectSpdScenesMatch(const std::string& folder) {
    SKIP_WITHOUT_SPD();
    for (const fs::path& path : MatchingSpdScenes(folder)) {
        SCOPED_TRACE(path.string());
        const ScenePair pair = ReadPair(path);
        EXPECT_EQ(DiffScenes(pair.nff, pair.sff), "");
    }
}

TEST(NffSpd, Size1ScenesMatchTheirSff) {
    ExpectSpdScenesMatch("1");
}
TEST(NffSpd, Size2ScenesMatchTheirSff) {
    ExpectSpdScenesMatch("2");
}
TEST(NffSpd, Size3ScenesMatchTheirSff) {
    ExpectSpdScenesMatch("3");
}
TEST(NffSpd, DefaultSizeScenesMatchTheirSff) {
    ExpectSpdScenesMatch("default");
}

// lattice asks for lights of 1/sqrt(6), which NFF cannot carry.
TEST(NffSpd, LatticeDiffersOnlyInLightBrightness) {
    SKIP_WITHOUT_SPD();
    for (const char* folder : {"1", "2"}) {
        SCOPED_TRACE(folder);
        ScenePair pair = ReadPair(SpdDir() / folder / "lattice.nff");
        for (Light& light : pair.sff.lights) {
            EXPECT_TRUE(Near(1.0 / std::sqrt(6.0), light.brightness.r));
            light.brightness = Rgb(1.0);
        }
        EXPECT_EQ(DiffScenes(pair.nff, pair.sff), "");
    }
}

// sombrero's RTrace surface takes the highlight coefficient 0.5 as Ks where NFF has Ks 0, and
// its height field keeps NFF order in the SFF.
TEST(NffSpd, SombreroDiffersOnlyInSpecularAndObjectOrder) {
    SKIP_WITHOUT_SPD();
    for (const char* folder : {"1", "2"}) {
        SCOPED_TRACE(folder);
        ScenePair pair = ReadPair(SpdDir() / folder / "sombrero.nff");
        ASSERT_EQ(pair.sff.surfaces.size(), 1u);
        Surface& s = pair.sff.surfaces[0];
        EXPECT_EQ(s.specular, Rgb(0.5));
        s.specular = Rgb(0.0);
        for (int k = 6; k < 9; ++k) s.written[k] = 0.0;
        std::reverse(pair.sff.objects.begin(), pair.sff.objects.end());
        EXPECT_EQ(DiffScenes(pair.nff, pair.sff), "");
    }
}

Image Render(const Scene& scene) {
    Warnings warnings;
    const RenderScene rs = BuildRenderScene(scene, BuildOptions{}, &warnings);
    const EmbreeScene embree(rs);
    RenderOptions options;
    options.width = options.height = 64;
    const CameraModel camera(rs.camera, options.width, options.height);
    const TextureSet textures(scene);
    const Tracer tracer(rs, embree, &textures, options, camera);
    return RenderImage(tracer, camera, options).image;
}

TEST(NffSpd, RendersTheSamePictureAsTheSff) {
    SKIP_WITHOUT_SPD();
    for (const char* folder : {"1", "2"})
        for (const fs::path& path : MatchingSpdScenes(folder)) {
            SCOPED_TRACE(path.string());
            const ScenePair pair = ReadPair(path);
            EXPECT_EQ(Render(pair.nff).pixels, Render(pair.sff).pixels);
        }
}

TEST(NffSpd, DetectionByContent) {
    SKIP_WITHOUT_SPD();
    for (const auto& entry : fs::directory_iterator(SpdDir() / "1")) {
        const std::string ext = entry.path().extension().string();
        if (ext != ".nff" && ext != ".sff" && ext != ".pov") continue;
        std::ifstream in(entry.path(), std::ios::binary);
        const std::string text((std::istreambuf_iterator<char>(in)),
                               std::istreambuf_iterator<char>());
        EXPECT_EQ(LooksLikeNff(text), ext == ".nff") << entry.path().string();
    }
}

}  // namespace
}  // namespace sfft
