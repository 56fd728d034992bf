#include <gtest/gtest.h>
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <sstream>
#include <vector>

#include "embree/embree_scene.h"
#include "geometry/aggregate.h"
#include "geometry/shapes.h"
#include "geometry/sphere.h"
#include "image/quantize.h"
#include "render/camera.h"
#include "render/coverage.h"
#include "render/sampler.h"
#include "sff/reader.h"

namespace sfft {
namespace {

// A sphere on a floor polygon under two lights, shifted by `offset` in every coordinate.
std::string TestScene(double offset, const char* extraObject = "") {
    std::ostringstream s;
    auto p = [&](double x, double y, double z) {
        s << x + offset << " " << y + offset << " " << z + offset;
    };
    s << "test\n";
    p(0, 4, 12);
    s << "\n";
    p(0, 0, 0);
    s << "\n0 1 0\n25 25\nColors\n0.2 0.3 0.4\n0.1 0.1 0.1\nLights\n1 ";
    p(5, 10, 5);
    s << " 1 1 1\n1 ";
    p(-6, 8, 2);
    s << " -0.5 0.5 0.5\n\nSurfaces\n"
         "1 0.9 0.3 0.2 0.8 0.8 0.8 0.3 0.3 0.3 40 0.2 0 0 0\n"
         "2 0.8 0.8 0.8 0.3 0.3 0.3 0 0 0 0 0 0\n"
         "1 0.9 0.9 0.9 0.1 0.1 0.1 0.2 0.2 0.2 100 0 0.7 0.7 0.7\n\nObjects\n1 1 1 ";
    p(0, 1, 0);
    s << " 1\n4 1 1 ";
    p(2.5, 0, 0);
    s << " 0.7 ";
    p(2.5, 2, 0);
    s << " 0.4\n2 3 1.5 ";
    p(-2.5, 1, 1);
    s << " 0.8 0.8 0.8\n5 2 1 ";
    p(0, 0, 0);
    s << " 1 1 1 -\n4 1 2 3 4\n\n-6 0 -6\n6 0 -6\n6 0 6\n-6 0 6\n\n" << extraObject;
    return s.str();
}

RenderScene BuildScene(const std::string& text) {
    Warnings warnings;
    const Scene scene = ReadSffText("test.sff", text, "", ReaderOptions{}, &warnings);
    return BuildRenderScene(scene, BuildOptions{}, &warnings);
}

Image Render(const std::string& text, int threads, int samplingLevels = 0) {
    Warnings warnings;
    const Scene scene = ReadSffText("test.sff", text, "", ReaderOptions{}, &warnings);
    RenderScene rs = BuildRenderScene(scene, BuildOptions{}, &warnings);
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    EmbreeScene embree(rs);
    RenderOptions options;
    options.width = options.height = 96;
    options.samplingLevels = samplingLevels;
    const CameraModel camera(rs.camera, options.width, options.height);
    const TextureSet textures(scene);
    const Tracer tracer(rs, embree, &textures, options, camera);
    return RenderImage(tracer, camera, options).image;
}

// An image larger than memory allows fails with a message that names it and what it needs,
// not a bare std::bad_alloc. The address space is capped so that it fails on any machine (its
// buffers are not touched, so with room it would start rendering 60000x60000).
TEST(Render, TooLargeAnImageSaysWhatItNeeds) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "AddressSanitizer reserves more address space than the cap allows";
#else
    Warnings warnings;
    const Scene scene = ReadSffText("test.sff", TestScene(0.0), "", ReaderOptions{}, &warnings);
    const RenderScene rs = BuildRenderScene(scene, BuildOptions{}, &warnings);
    const EmbreeScene embree(rs);
    RenderOptions options;
    options.width = options.height = 60000;  // 43 GB of float pixels
    const CameraModel camera(rs.camera, options.width, options.height);
    const TextureSet textures(scene);
    const Tracer tracer(rs, embree, &textures, options, camera);
    rlimit saved;
    ASSERT_EQ(getrlimit(RLIMIT_AS, &saved), 0);
    rlimit capped = saved;
    capped.rlim_cur = std::min<rlim_t>(saved.rlim_cur, rlim_t{16} << 30);
    ASSERT_EQ(setrlimit(RLIMIT_AS, &capped), 0);
    std::string message;
    try {
        RenderImage(tracer, camera, options);
    } catch (const std::runtime_error& e) {
        message = e.what();
    }
    setrlimit(RLIMIT_AS, &saved);
    EXPECT_EQ(message.rfind("not enough memory for a 60000x60000 image: it needs ", 0), 0u)
        << message;
    EXPECT_EQ(message.substr(message.size() - 3), " GB") << message;
#endif
}

// A red stick between two corner columns, in front of a blue back wall and just right of the
// edge of a green wall: adaptive and semi-adaptive supersampling split the pixels on the green
// wall's edge, and only rays tested against the whole scene can find the stick, which no
// corner ray meets (retrying against the scene, i1, does not help: the rays meet the back wall,
// which the corners saw).
TEST(Render, SupersamplingRaysFindWhatTheCornersMissOnlyWithSceneScope) {
    const std::string view =
        "scope\n0 0 10\n0 0 0\n0 1 0\n11.42 11.42\nColors\n0 0 0\n0 0 0\nLights\n"
        "1 0 0 10 1 1 1\n\nSurfaces\n1 0 1 0 0.8 0.8 0.8 0 0 0 1 0 0 0 0\n"
        "1 1 0 0 0.8 0.8 0.8 0 0 0 1 0 0 0 0\n1 0 0 1 0.8 0.8 0.8 0 0 0 1 0 0 0 0\n\nObjects\n"
        "2 3 1 0 0 -1 20 20 0.1\n";  // the back wall
    Warnings warnings;
    const Scene viewOnly = ReadSffText("scope.sff", view, "", ReaderOptions{}, &warnings);
    RenderOptions options;
    options.width = options.height = 16;
    options.samplingLevels = 3;
    const RenderScene frame = BuildRenderScene(viewOnly, BuildOptions{}, &warnings);
    const CameraModel camera(frame.camera, options.width, options.height);
    // Where the corner ray of a column (on the middle row) crosses the plane at depth z.
    auto cornerX = [&](int column, double z) {
        Rng rng(1);
        const Ray r = camera.RayThrough(column, 8, rng);
        const Vec3 org = r.org + frame.worldOrigin;
        return org.x + (z - org.z) / r.dir.z * r.dir.x;
    };
    // Fractions of the way from corner column 8 to 9, at depth z.
    auto between = [&](double f, double z) {
        return cornerX(8, z) + f * (cornerX(9, z) - cornerX(8, z));
    };
    std::ostringstream objects;
    objects << "2 1 1 " << between(0.3, 0.0) - 5.0 << " 0 0 5 5 0.1\n"  // green, up to 0.3
            << "2 2 1 " << between(0.5, 0.5) << " 0 0.5 "
            << 0.5 * (between(0.6, 0.5) - between(0.4, 0.5)) << " 5 0.1\n";  // red, 0.4 to 0.6
    const Scene scene =
        ReadSffText("scope.sff", view + objects.str(), "", ReaderOptions{}, &warnings);
    const RenderScene rs = BuildRenderScene(scene, BuildOptions{}, &warnings);
    EmbreeScene embree(rs);
    const TextureSet textures(scene);
    auto redInColumn8 = [&](SupersampleScope scope, AntialiasMode mode) {
        options.supersampleScope = scope;
        options.antialias = mode;
        const Tracer tracer(rs, embree, &textures, options, camera);
        const Image image = RenderImage(tracer, camera, options).image;
        double red = 0.0;
        for (int y = 0; y < options.height; ++y) red += image.pixels[(y * options.width + 8) * 3];
        return red;
    };
    for (AntialiasMode mode : {AntialiasMode::Adaptive, AntialiasMode::SemiAdaptive}) {
        EXPECT_EQ(redInColumn8(SupersampleScope::Corners, mode), 0.0);
        EXPECT_EQ(redInColumn8(SupersampleScope::CornersThenScene, mode), 0.0);
        EXPECT_GT(redInColumn8(SupersampleScope::Scene, mode), 0.5);
    }
}

TEST(Render, SameImageForAnyThreadCount) {
    const std::string scene = TestScene(0.0);
    const Image one = Render(scene, 1, 2);
    const Image two = Render(scene, 2, 2);
    const Image four = Render(scene, 4, 2);
    EXPECT_EQ(one.pixels, two.pixels);
    EXPECT_EQ(one.pixels, four.pixels);
}

// TestScene(0), or another scene, made ready for RenderImage at a size, for tests that call it
// themselves.
struct TestSceneRender {
    TestSceneRender(int width, int height, const std::string& text = TestScene(0.0))
        : scene(ReadSffText("test.sff", text, "", ReaderOptions{}, &warnings)),
          rs(BuildRenderScene(scene, BuildOptions{}, &warnings)),
          embree(rs),
          options(SizedOptions(width, height)),
          camera(rs.camera, width, height),
          textures(scene),
          tracer(rs, embree, &textures, options, camera) {}
    static RenderOptions SizedOptions(int width, int height) {
        RenderOptions options;
        options.width = width;
        options.height = height;
        return options;
    }
    Warnings warnings;
    const Scene scene;
    const RenderScene rs;
    const EmbreeScene embree;
    RenderOptions options;
    const CameraModel camera;
    const TextureSet textures;
    const Tracer tracer;
};

// With only 8-bit pixels wanted, the render keeps no float image and its bytes are the float
// render's, quantised.
TEST(Render, BytePixelsAreTheQuantisedImage) {
    TestSceneRender r(90, 70);
    const RenderResult floats = RenderImage(r.tracer, r.camera, r.options);
    r.options.bytePixels = true;
    const RenderResult bytes = RenderImage(r.tracer, r.camera, r.options);
    EXPECT_TRUE(bytes.image.pixels.empty());
    ASSERT_EQ(bytes.bytes.width, 90);
    ASSERT_EQ(bytes.bytes.height, 70);
    ASSERT_EQ(bytes.bytes.pixels.size(), floats.image.pixels.size());
    int lit = 0;
    for (size_t i = 0; i < floats.image.pixels.size(); ++i) {
        ASSERT_EQ(bytes.bytes.pixels[i], QuantizeByte(floats.image.pixels[i])) << i;
        lit += bytes.bytes.pixels[i] > 0;
    }
    EXPECT_GT(lit, 1000);
}

// With a row sink the bytes leave in image order, band by band, as the same bytes, and no
// image is kept; with two threads bands finish out of order and wait their turn.
TEST(Render, RowSinkGetsTheRowsInOrder) {
    TestSceneRender r(90, 150);  // ten bands
    const RenderOptions& options = r.options;
    r.options.bytePixels = true;
    const Tracer& tracer = r.tracer;
    const CameraModel& camera = r.camera;
    const RenderResult kept = RenderImage(tracer, camera, options);
    for (int threads : {1, 2}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        std::vector<unsigned char> streamed;
        int calls = 0;
        const RenderResult result = RenderImage(
            tracer, camera, options, {}, [&](const unsigned char* rgb, int firstRow, int count) {
                EXPECT_EQ(firstRow * options.width * 3, static_cast<int>(streamed.size()));
                streamed.insert(streamed.end(), rgb, rgb + count * options.width * 3);
                ++calls;
            });
        EXPECT_TRUE(result.bytes.pixels.empty());
        EXPECT_TRUE(result.image.pixels.empty());
        EXPECT_GT(calls, 1);
        ASSERT_EQ(streamed.size(), kept.bytes.pixels.size());
        EXPECT_TRUE(std::equal(streamed.begin(), streamed.end(), kept.bytes.pixels.begin()));
    }
    // A sink that fails (a full disk) ends the render with its error.
    EXPECT_THROW(RenderImage(tracer, camera, options, {},
                             [](const unsigned char*, int, int) {
                                 throw InputError("cannot write out.pic");
                             }),
                 InputError);
}

TEST(Render, NoNonFinitePixelsAndSomethingIsLit) {
    const Image img = Render(TestScene(0.0), 2);
    EXPECT_EQ(FindNonFinitePixels(img).count, 0u);
    double sum = 0.0;
    for (float v : img.pixels) {
        ASSERT_TRUE(std::isfinite(v));
        sum += v;
    }
    EXPECT_GT(sum / img.pixels.size(), 0.1);
}

// The count behind --check-finite: one per pixel with any NaN or infinite channel.
TEST(Render, NonFinitePixelsAreCountedAndLocated) {
    Image img;
    img.width = 4;
    img.height = 3;
    img.pixels.assign(4 * 3 * 3, 0.5f);
    EXPECT_EQ(FindNonFinitePixels(img).count, 0u);
    img.pixels[(1 * 4 + 2) * 3 + 1] = std::nanf("");  // pixel (2, 1), green
    img.pixels[(2 * 4 + 0) * 3 + 0] = INFINITY;       // pixel (0, 2), red and blue
    img.pixels[(2 * 4 + 0) * 3 + 2] = -INFINITY;
    img.pixels[(0 * 4 + 3) * 3 + 2] = 1e30f;  // large but finite
    const NonFinitePixels found = FindNonFinitePixels(img);
    EXPECT_EQ(found.count, 2u);
    EXPECT_EQ(found.x, 2);
    EXPECT_EQ(found.y, 1);
    // A band of rows, as each band of a render is checked.
    const NonFinitePixels lastRow = FindNonFinitePixels(img, 2, 3);
    EXPECT_EQ(lastRow.count, 1u);
    EXPECT_EQ(lastRow.x, 0);
    EXPECT_EQ(lastRow.y, 2);
    EXPECT_EQ(FindNonFinitePixels(img, 0, 1).count, 0u);
    // Bands (or rows) added in image order: the first one found stays first.
    NonFinitePixels total = FindNonFinitePixels(img, 0, 1);
    total.Add(FindNonFinitePixels(&img.pixels[1 * 4 * 3], 4, 1, 1));
    total.Add(lastRow);
    EXPECT_EQ(total.count, 2u);
    EXPECT_EQ(total.x, 2);
    EXPECT_EQ(total.y, 1);
}

// Rows are tested four values at a time first: a bad value anywhere in a row, the tail
// included, is found.
TEST(Render, NonFinitePixelsFoundAtEveryPositionOfARow) {
    const int width = 7;  // 21 values: five groups of four and one more
    for (float bad : {std::nanf(""), INFINITY, -INFINITY})
        for (int i = 0; i < width * 3; ++i) {
            std::vector<float> row(width * 3, 0.25f);
            row[i] = bad;
            const NonFinitePixels found = FindNonFinitePixels(row.data(), width, 5, 1);
            EXPECT_EQ(found.count, 1u) << i;
            EXPECT_EQ(found.x, i / 3);
            EXPECT_EQ(found.y, 5);
        }
    const std::vector<float> finite(width * 3, 3e38f);
    EXPECT_EQ(FindNonFinitePixels(finite.data(), width, 0, 1).count, 0u);
}

// The same scene near the origin and 90000 away renders the same picture: no acne, no
// lost shadows (rendering is relative to the eye; quadrics relative to their centres).
TEST(Render, FarFromTheOriginMatches) {
    const Image near = Render(TestScene(0.0), 2);
    for (double offset : {9000.0, -90000.0}) {
        const Image far = Render(TestScene(offset), 2);
        int over = 0;
        for (size_t i = 0; i < near.pixels.size(); ++i)
            if (std::abs(near.pixels[i] - far.pixels[i]) > 0.02) ++over;
        EXPECT_LE(over, static_cast<int>(near.pixels.size() / 200)) << "offset " << offset;
    }
}

// Renders the objects in `objects` on a lit floor and returns the image.
Image RenderObjects(const std::string& objects) {
    const std::string scene =
        "t\n4 5 9\n0 0.8 0\n0 1 0\n25 25\nc\n0.2 0.3 0.4\n0.1 0.1 0.1\nl\n1 5 10 5 1 1 1\n\n"
        "s\n1 0.9 0.3 0.2 0.8 0.8 0.8 0.3 0.3 0.3 40 0.2 0 0 0\n"
        "2 0.8 0.8 0.8 0.3 0.3 0.3 0 0 0 0 0 0\n\no\n"
        "5 2 1 0 -0.001 0 1 1 1 -\n4 1 2 3 4\n\n-6 0 -6\n6 0 -6\n6 0 6\n-6 0 6\n\n" +
        objects;
    return Render(scene, 2);
}

int PixelsOver(const Image& a, const Image& b, float limit) {
    int over = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i)
        if (std::abs(a.pixels[i] - b.pixels[i]) > limit) ++over;
    return over;
}

// Textures are looked up at the same point relative to the scene wherever it lies: the centre
// row of corners meets the floor along a checker cell boundary (z = 0), where near the origin
// the hit points' rounding error alone would pick the cells.
TEST(Render, TexturesMatchExactlyFarFromTheOrigin) {
    auto checkered = [](double offset) {
        std::ostringstream textures;
        textures << "\nTextures\n1 4 1 0 0 " << offset << " 0 1 0 " << offset + 0.5 << " 0 0 1 "
                 << offset << " 0 0 0 1 1\n";
        return TestScene(offset, textures.str().c_str());
    };
    const Image near = Render(checkered(0.0), 2);
    for (double offset : {9000.0, -90000.0})
        EXPECT_EQ(PixelsOver(Render(checkered(offset), 2), near, 0.0f), 0) << "offset " << offset;
}

// A box minus a box that shares three of its faces is the remaining box, with no speckles
// where the faces coincide.
TEST(Render, CsgCoincidentFacesRenderClean) {
    const Image csg =
        RenderObjects("66 0 0 0 1\n2 1 1 0 1 0 1 1 1\n66 1\n2 1 1 0.5 1 0 0.5 1 1\n66 2\n");
    const Image box = RenderObjects("2 1 1 -0.5 1 0 0.5 1 1\n");
    EXPECT_LE(PixelsOver(csg, box, 0.02), 3);
}

// A transformed quadric renders as the same quadric placed directly.
TEST(Render, TransformedSphereMatchesThePlacedOne) {
    const Image moved = RenderObjects("1 1 1 0 0 0 1\n65 0 1 0 0 0.5 0 1 0 1 0 0 1 -0.5 0 0 0 1\n");
    const Image placed = RenderObjects("1 1 1 0.5 1 -0.5 1\n");
    EXPECT_LE(PixelsOver(moved, placed, 0.02), 3);
}

// The reference never hits a polygon parallel to the z axis at exactly 45 degrees to x and y (its
// inside test projects it onto a line); --compat=rtrace reproduces that, the default shows the
// polygon.
TEST(Render, DiagonalVerticalPolygonHiddenOnlyInRtraceCompatibility) {
    const std::string wall = "5 1 1 0 0 0 1 1 1 -\n4 1 2 3 4\n\n1 -1 0\n1 -1 2\n-1 1 2\n-1 1 0\n\n";
    Warnings warnings;
    const Scene scene =
        ReadSffText("test.sff", TestScene(0.0, wall.c_str()), "", ReaderOptions{}, &warnings);
    BuildOptions options;
    const size_t shown = BuildRenderScene(scene, options, &warnings).polygonNormals.size();
    options.compat.rtraceDefects = true;
    const size_t hidden = BuildRenderScene(scene, options, &warnings).polygonNormals.size();
    EXPECT_EQ(shown, hidden + 1);
    EXPECT_NE(warnings.All().back().find("45 degrees"), std::string::npos);
}

// The reference shades a CSG hit with what the tree path it records for the hit inherits, and
// a crossing it finds by asking a child again is recorded one level short: in (A - B) | D with a
// surface on the difference, the part of B's surface seen through the dent keeps B's own surface
// (docs/format-notes.md). --compat=rtrace reproduces that; otherwise the difference's surface
// applies to all of it.
TEST(Render, CsgShadingFollowsTheReferencePathOnlyInRtraceCompatibility) {
    const std::string text =
        "t\n0 0 -5\n0 0 0\n0 1 0\n20 20\nc\n0.2 0.3 0.4\n0.1 0.1 0.1\nl\n1 5 10 -5 1 1 1\n\n"
        "s\n1 0.9 0.3 0.2 0.8 0.8 0.8 0.3 0.3 0.3 40 0.2 0 0 0\n"
        "2 0.8 0.8 0.8 0.3 0.3 0.3 0 0 0 0 0 0\n\no\n"
        "66 0 0 0 0\n66 0 2 0 1\n2 1 1 0 0 0 1 1 1\n66 1\n1 1 1 0 0 -1 0.5\n66 2\n66 1\n"
        "1 1 1 5 5 5 0.5\n66 2\n";
    Warnings warnings;
    const Scene scene = ReadSffText("test.sff", text, "", ReaderOptions{}, &warnings);
    auto surfaceSeen = [&](bool rtrace, const Vec3& from) {
        BuildOptions options;
        options.compat.rtraceDefects = rtrace;
        const RenderScene rs = BuildRenderScene(scene, options, &warnings);
        Hit hit;
        EXPECT_TRUE(IntersectPrim(rs, rs.groups.at(0).prim, {from - rs.worldOrigin, Vec3(0, 0, 1)},
                                  1e-6, 1e30, -1, &hit));
        return rs.prims[hit.prim].surface;
    };
    // Through the dent: the sphere's far side.
    EXPECT_EQ(surfaceSeen(false, Vec3(0, 0, -5)), 1);
    EXPECT_EQ(surfaceSeen(true, Vec3(0, 0, -5)), 0);
    // The box's face, found first: its whole path, the difference's surface.
    EXPECT_EQ(surfaceSeen(false, Vec3(0.8, 0.8, -5)), 1);
    EXPECT_EQ(surfaceSeen(true, Vec3(0.8, 0.8, -5)), 1);
}

// A few small objects far from each other in front of the eye.
const char* kSparseScene =
    "sparse\n0 0 20\n0 0 0\n0 1 0\n30 30\nColors\n0.2 0.3 0.4\n0.1 0.1 0.1\n"
    "Lights\n1 5 10 20 1 1 1\n\nSurfaces\n1 0.9 0.3 0.2 0.8 0.8 0.8 0 0 0 0 0 0 0 0\n\n"
    "Objects\n1 1 1 -6 -5 0 0.7\n1 1 1 3 2 -4 1.2\n4 1 1 0 0 0 0.5 1 3 0 0.3\n\n";

// `count` unit-sized spheres along x, `step` apart (a pile of nearly coincident ones for a small
// step), before the eye of kSparseScene.
std::string SphereRow(int count, double step) {
    std::ostringstream s;
    s << std::string(kSparseScene, strstr(kSparseScene, "Objects\n") + 8 - kSparseScene);
    for (int i = 0; i < count; ++i) s << "1 1 1 " << step * i << " 0 0 " << 1.0 + 0.002 * i << "\n";
    s << "\n";
    return s.str();
}

TEST(EmbreeScene, UserBoxDepthCountsTheBoxesOverAPoint) {
    EXPECT_LT(UserBoxDepth(BuildScene(kSparseScene)), 0.1);
    EXPECT_LT(UserBoxDepth(BuildScene(SphereRow(20, 3.0))), 1.0);  // apart
    // Concentric: the sum of the spheres' cubes over the largest one's.
    double cubes = 0.0;
    for (int i = 0; i < 20; ++i) cubes += std::pow(1.0 + 0.002 * i, 3);
    EXPECT_NEAR(UserBoxDepth(BuildScene(SphereRow(20, 0.0))), cubes / std::pow(1.038, 3), 1e-3);
}

TEST(EmbreeScene, PiledUpSpheresGiveTheNearestHit) {
    // Deep enough for clusters of spheres; every ray's hit must be the nearest root of all the
    // spheres, found by testing each, and every shadow ray blocked when some sphere blocks it.
    const std::string text = SphereRow(120, 0.01);
    const RenderScene rs = BuildScene(text);
    ASSERT_GT(UserBoxDepth(rs), 8.0);
    EmbreeScene embree(rs);
    const int size = 128;
    const CameraModel camera(rs.camera, size, size);
    Rng rng(0);
    int hits = 0, blockedShadows = 0;
    for (int y = 0; y <= size; ++y)
        for (int x = 0; x <= size; ++x) {
            TraceRay ray;
            ray.ray = camera.RayThrough(x, y, rng);
            double nearest = INFINITY;
            for (const Sphere& s : rs.spheres) {
                double t;
                if (NearestRoot(SphereRoots(s, ray.ray), 0.0, nearest, false, &t)) nearest = t;
            }
            Hit hit;
            const bool found = embree.Intersect(ray, &hit);
            ASSERT_EQ(found, std::isfinite(nearest)) << x << "," << y;
            hits += found;
            if (!found) continue;
            EXPECT_NEAR(hit.t, nearest, 1e-5 * nearest) << x << "," << y;
            // Shadow rays from the hit, leaving the source sphere as the renderer's do: out of
            // the pile, or into it, ending among the surfaces of its first few neighbours,
            // against testing each sphere.
            const Vec3 p = ray.ray.org + hit.t * ray.ray.dir;
            const Vec3 middle(0.6, 0.0, 0.0);
            const double into = 0.002 * ((7 * x + 3 * y) % 20 + 1);
            const Vec3 target = (x + y) % 3 == 0 ? p + (p - middle) : p + into * (middle - p);
            TraceRay shadow;
            shadow.ray = {p, glm::normalize(target - p)};
            shadow.tMin = 1e-6;
            shadow.tMax = glm::length(target - p);
            shadow.source = hit.prim;
            shadow.sourceSkipped = true;
            bool blocked = false;
            for (size_t k = 0; k < rs.spheres.size(); ++k) {
                double t;
                blocked = blocked || (rs.spherePrim[k] != hit.prim &&
                                      NearestRoot(SphereRoots(rs.spheres[k], shadow.ray),
                                                  shadow.tMin, shadow.tMax, false, &t));
            }
            EXPECT_EQ(embree.Occluded(shadow), blocked) << x << "," << y;
            blockedShadows += blocked;
        }
    EXPECT_GT(hits, 150);
    EXPECT_GT(blockedShadows, 50);
    EXPECT_GT(hits - blockedShadows, 50);
    // The coherent (packet) path finds the same hits.
    std::vector<TraceRay> row(size + 1);
    std::vector<Hit> single(size + 1), packed(size + 1);
    std::unique_ptr<bool[]> singleFound(new bool[size + 1]), packedFound(new bool[size + 1]);
    for (int x = 0; x <= size; ++x) {
        row[x].ray = camera.RayThrough(x, size / 2, rng);
        singleFound[x] = embree.Intersect(row[x], &single[x]);
    }
    embree.IntersectCoherent(row.data(), size + 1, packed.data(), packedFound.get());
    for (int x = 0; x <= size; ++x) {
        ASSERT_EQ(packedFound[x], singleFound[x]) << x;
        if (singleFound[x]) {
            EXPECT_EQ(packed[x].t, single[x].t) << x;
        }
    }
}

// Shadow rays are answered without Embree when they miss the box of everything they could
// meet: the floor's own rays (the largest primitive) only the box of the rest. Rays off the
// floor, off the sphere and from nowhere, past everything or into it, against testing each
// primitive (BruteForceAggregate).
TEST(EmbreeScene, ShadowRaysMatchTestingEachPrimitive) {
    const RenderScene rs = BuildScene(TestScene(0.0));
    const EmbreeScene embree(rs);
    int floor = -1, sphere = -1;
    for (size_t i = 0; i < rs.prims.size(); ++i) {
        if (rs.prims[i].kind == PrimKind::Polygon) floor = static_cast<int>(i);
        if (rs.prims[i].kind == PrimKind::Sphere) sphere = static_cast<int>(i);
    }
    ASSERT_GE(floor, 0);
    ASSERT_GE(sphere, 0);
    const Vec3 centre = rs.spheres[rs.prims[sphere].index].center;
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> u(-1, 1);
    int blocked = 0, open = 0;
    for (int i = 0; i < 4000; ++i) {
        TraceRay shadow;
        Vec3 from, normal;
        Vec3 to = Vec3(8.0 * u(gen), 6.0 * u(gen), 8.0 * u(gen)) - rs.worldOrigin;
        if (i % 3 == 0) {  // off the floor (y = 0 before the shift to the eye)
            from = Vec3(6.0 * u(gen), 0.0, 6.0 * u(gen)) - rs.worldOrigin;
            normal = Vec3(0, 1, 0);
            shadow.source = floor;
        } else if (i % 3 == 1) {  // off the sphere, down through the floor as well
            normal = glm::normalize(Vec3(u(gen), u(gen), u(gen)));
            from = centre + normal;
            shadow.source = sphere;
        } else {  // from no primitive, high above, down through everything
            from = Vec3(8.0 * u(gen), 9.0, 8.0 * u(gen)) - rs.worldOrigin;
            to = Vec3(8.0 * u(gen), -1.0, 8.0 * u(gen)) - rs.worldOrigin;
            normal = glm::normalize(to - from);
            shadow.source = -1;
        }
        shadow.ray = {from, glm::normalize(to - from)};
        shadow.tMin = 1e-6;
        shadow.tMax = glm::length(to - from);
        shadow.sourceSkipped = shadow.source >= 0;
        shadow.offsetNormal = i % 3 == 0 ? normal : Vec3(0.0);
        if (glm::dot(shadow.ray.dir, normal) <= 0.0) continue;  // into its own surface
        const bool expected = BruteForceAggregate(rs).Occluded(shadow);
        EXPECT_EQ(embree.Occluded(shadow), expected) << i;
        blocked += expected;
        open += !expected;
    }
    EXPECT_GT(blocked, 200);
    EXPECT_GT(open, 200);
}

TEST(EmbreeScene, SharedAndCopiedMeshBuffersFindTheSameHits) {
    // The builder leaves room for Embree's 16-byte vertex loads, so Embree shares the mesh;
    // without that room the vertices are copied. Both must give the same hits.
    const RenderScene shared = BuildScene(TestScene(0.0));
    ASSERT_FALSE(shared.polygonMesh.indices.empty());
    EXPECT_GT(shared.polygonMesh.vertices.capacity(), shared.polygonMesh.vertices.size());
    RenderScene copied = shared;
    copied.polygonMesh.vertices.shrink_to_fit();
    ASSERT_EQ(copied.polygonMesh.vertices.capacity(), copied.polygonMesh.vertices.size());
    const EmbreeScene a(shared), b(copied);
    const CameraModel camera(shared.camera, 48, 48);
    Rng rng(0);
    int floorHits = 0;
    for (int y = 0; y <= 48; ++y)
        for (int x = 0; x <= 48; ++x) {
            TraceRay ray;
            ray.ray = camera.RayThrough(x, y, rng);
            Hit ha, hb;
            const bool fa = a.Intersect(ray, &ha), fb = b.Intersect(ray, &hb);
            ASSERT_EQ(fa, fb) << x << "," << y;
            if (!fa) continue;
            EXPECT_EQ(ha.prim, hb.prim);
            EXPECT_EQ(ha.t, hb.t);
            floorHits += shared.prims[ha.prim].kind == PrimKind::Polygon;
        }
    EXPECT_GT(floorHits, 100);
}

TEST(EyeCoverage, CoversEveryCornerWhoseRayHitsAndCullsTheRest) {
    const RenderScene rs = BuildScene(kSparseScene);
    EmbreeScene embree(rs);
    const int size = 200;
    const CameraModel camera(rs.camera, size, size);
    const EyeCoverage coverage(rs, camera, size, size);
    Rng rng(0);
    int hits = 0, culled = 0;
    for (int y = 0; y <= size; ++y)
        for (int x = 0; x <= size; ++x) {
            TraceRay ray;
            ray.ray = camera.RayThrough(x, y, rng);
            Hit hit;
            const bool found = embree.Intersect(ray, &hit);
            hits += found;
            if (!coverage.MayHit(x, y)) {
                ++culled;
                EXPECT_FALSE(found) << x << "," << y;
            }
        }
    EXPECT_GT(hits, 300);
    EXPECT_GT(culled, size * size / 2);  // the objects cover a small part of the image
}

// The corner loop fills whole runs of culled corners at once, trusting SameTileCount.
TEST(EyeCoverage, SameTileCountSpansCornersOfOneAnswer) {
    const RenderScene rs = BuildScene(kSparseScene);
    const int size = 61;  // not a multiple of the tile size
    const CameraModel camera(rs.camera, size, size);
    const EyeCoverage coverage(rs, camera, size, size);
    int changes = 0;
    for (int y = 0; y <= size; ++y)
        for (int x = 0; x <= size; ++x)
            for (int step : {1, -1}) {
                const int count = EyeCoverage::SameTileCount(x, step);
                ASSERT_GE(count, 1);
                for (int k = 1; k < count && x + k * step >= 0 && x + k * step <= size; ++k)
                    EXPECT_EQ(coverage.MayHit(x + k * step, y), coverage.MayHit(x, y));
                // The next corner begins another tile, whose answer may differ.
                const int next = x + count * step;
                if (next >= 0 && next <= size)
                    changes += coverage.MayHit(next, y) != coverage.MayHit(x, y);
            }
    EXPECT_GT(changes, 0);  // the scene's objects leave covered and culled tiles side by side
}

// RowMayHit answers for a whole row of corners what MayHit answers for each.
TEST(EyeCoverage, RowMayHitIsWhetherAnyCornerOfTheRowMayHit) {
    const RenderScene rs = BuildScene(kSparseScene);
    const int size = 203;
    const CameraModel camera(rs.camera, size, size);
    const EyeCoverage coverage(rs, camera, size, size);
    int culledRows = 0;
    for (int y = 0; y <= size; ++y) {
        bool any = false;
        for (int x = 0; x <= size; ++x) any = any || coverage.MayHit(x, y);
        EXPECT_EQ(coverage.RowMayHit(y), any) << y;
        culledRows += !any;
    }
    EXPECT_GT(culledRows, 20);
    EXPECT_LT(culledRows, size - 20);  // and some rows hold objects
}

// Rows between two culled corner rows are filled with the background pixel without resolving
// each pixel; with a mask wanted every pixel is resolved. The pictures are the same.
TEST(Render, BackgroundRowsAreThePixelsTheirCornersGive) {
    TestSceneRender r(203, 203, kSparseScene);
    const RenderResult fast = RenderImage(r.tracer, r.camera, r.options);
    r.options.wantMask = true;
    const RenderResult resolved = RenderImage(r.tracer, r.camera, r.options);
    ASSERT_EQ(fast.image.pixels.size(), resolved.image.pixels.size());
    EXPECT_EQ(fast.image.pixels, resolved.image.pixels);
    r.options.wantMask = false;
    r.options.bytePixels = true;
    const RenderResult bytes = RenderImage(r.tracer, r.camera, r.options);
    for (size_t i = 0; i < resolved.image.pixels.size(); ++i)
        ASSERT_EQ(bytes.bytes.pixels[i], QuantizeByte(resolved.image.pixels[i])) << i;
}

TEST(EyeCoverage, EverythingWithAnApertureOrAnObjectAroundTheEye) {
    const RenderScene rs = BuildScene(kSparseScene);
    Lens lens;
    lens.aperture = 0.1;
    const CameraModel withLens(rs.camera, 64, 64, lens);
    const EyeCoverage lensCoverage(rs, withLens, 64, 64);
    const RenderScene around =
        BuildScene(std::string(kSparseScene, strlen(kSparseScene) - 1) + "1 1 1 0 0 20 100\n\n");
    const CameraModel pinhole(around.camera, 64, 64);
    const EyeCoverage aroundCoverage(around, pinhole, 64, 64);
    for (int y = 0; y <= 64; y += 8) {
        for (int x = 0; x <= 64; x += 8) {
            EXPECT_TRUE(lensCoverage.MayHit(x, y));
            EXPECT_TRUE(aroundCoverage.MayHit(x, y));
        }
        EXPECT_TRUE(lensCoverage.RowMayHit(y));
        EXPECT_TRUE(aroundCoverage.RowMayHit(y));
    }
}

}  // namespace
}  // namespace sfft
