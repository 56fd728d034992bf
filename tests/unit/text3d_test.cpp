#include "geometry/text3d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>

#include "geometry/box.h"

namespace sfft {
namespace {

namespace fs = std::filesystem;

const fs::path kRepo = fs::path(__FILE__).parent_path().parent_path().parent_path();
const std::string kFont = (kRepo / "tests/data/text3d/test.ppf").string();
const std::string kEncoding = (kRepo / "tests/data/text3d/test.ppe").string();

std::string WriteTemp(const std::string& name, const std::string& text) {
    const fs::path dir = fs::temp_directory_path() / "sfftrace_text3d_test";
    fs::create_directories(dir);
    const fs::path path = dir / name;
    std::ofstream(path) << text;
    return path.string();
}

// Runs `fn`, which must throw InputError at `line` with `part` in its message.
void ExpectInputError(const std::function<void()>& fn, int line, const std::string& part) {
    try {
        fn();
        ADD_FAILURE() << "no error; expected line " << line << ": " << part;
    } catch (const InputError& e) {
        EXPECT_EQ(e.Loc().line, line) << e.what();
        EXPECT_NE(e.Message().find(part), std::string::npos) << e.what();
    }
}

const Font& TestFont() {
    static const Font font = LoadFont(kFont, {});
    return font;
}

GlyphPrism Prism(const std::string& glyph, double depth,
                 const glm::dmat3& frame = glm::dmat3(1.0)) {
    GlyphPrism g;
    g.outline = TestFont().glyphs.at(glyph);
    g.frame = frame;
    g.inverse = glm::inverse(frame);
    g.depth = depth;
    return g;
}

void ExpectVecNear(const Vec3& a, const Vec3& b, double tol) {
    EXPECT_NEAR(a.x, b.x, tol);
    EXPECT_NEAR(a.y, b.y, tol);
    EXPECT_NEAR(a.z, b.z, tol);
}

TEST(Text3dFont, ParsesContoursAndBounds) {
    const Font& font = TestFont();
    EXPECT_EQ(font.glyphs.size(), 5u);
    const GlyphOutline& square = *font.glyphs.at("square");
    ASSERT_EQ(square.contours.size(), 1u);
    ASSERT_EQ(square.contours[0].size(), 4u);
    EXPECT_FALSE(square.contours[0][0].cubic);
    EXPECT_EQ(square.contours[0][3].p[3], Vec2(0, 0));  // closes on the first point
    EXPECT_EQ(font.glyphs.at("frame")->contours.size(), 2u);
    const GlyphOutline& dome = *font.glyphs.at("dome");
    ASSERT_TRUE(dome.contours[0][1].cubic);
    EXPECT_EQ(dome.contours[0][1].p[1], Vec2(1, 1));
    EXPECT_EQ(dome.contours[0][1].p[3], Vec2(0, 0));
    EXPECT_DOUBLE_EQ(dome.upper.y, 0.75);  // the curve's top, below its control points
    EXPECT_DOUBLE_EQ(dome.upper.x, 1.0);
    const GlyphOutline& bar = *font.glyphs.at("bar");
    EXPECT_EQ(bar.lower, Vec2(-0.25, 0));
    EXPECT_EQ(bar.upper, Vec2(0.5, 2));
}

// The reference's glyph box starts at x = 0, and its bottom misses the low part of a cubic
// that also raises the top so far: here the first segment dips below y = -0.24 and ends at 1.
TEST(Text3dFont, ReferenceBoxKeepsTheReferenceDefects) {
    const Font font = ParseFont("f", "/dip 1 3 c .2 0 .5 -.5 .8 -.25 l .5 1 l .4 .2\n");
    const GlyphOutline& g = *font.glyphs.at("dip");
    EXPECT_NEAR(g.lower.y, -0.2414363, 1e-6);  // the segment's true bottom
    Vec2 lower, upper;
    ReferenceGlyphBox(g, &lower, &upper);
    EXPECT_EQ(lower, Vec2(0.0, 0.0));  // the first point's y; the line at 0.2 is above it
    EXPECT_DOUBLE_EQ(upper.y, 1.0);
    EXPECT_DOUBLE_EQ(upper.x, g.upper.x);
}

TEST(Text3dFont, FirstOfTwoEqualNamesWins) {
    const Font font = ParseFont("f", "/a 1 1 l 0 0\n/a 1 1 l 5 5\n");
    EXPECT_EQ(font.glyphs.at("a")->lower, Vec2(0, 0));
}

TEST(Text3dFont, ErrorsNameFileAndLine) {
    struct Case {
        const char* text;
        int line;
        const char* part;
    } cases[] = {
        {"junk\n", 1, "expected a glyph '/NAME', found 'junk'"},
        {"/\n", 1, "glyph name missing"},
        {"/a\n0\n", 2, "the number of contours of glyph /a must be at least 1"},
        {"/a\n1\n1.5\n", 3, "expected the number of segments of contour 1 of glyph /a"},
        {"/a\n1\n2\nl 0 0\nx 1 1\n", 5, "unknown segment type 'x' of contour 1 of glyph /a"},
        {"/a\n1\n1\nl 0 zz\n", 4, "expected a coordinate of contour 1 of glyph /a, found 'zz'"},
        {"/a\n1\n1\nl nan 0\n", 4, "found 'nan'"},
        {"/a\n2\n1\nl 0 0\n3\nc 0 0\n1 1\n", 7, "the file ends where a coordinate"},
        // A large count the rest of the file cannot hold is refused before room is made for it.
        {"/a\n2\n1\nl 0 0\n5000\nc 0 0\n1 1\n", 5,
         "the number of segments of contour 2 of glyph /a is 5000, more than the rest of the "
         "file holds (11 bytes)"},
        {"/a\n1\n2147483647\nl 0 0\n", 3,
         "the number of segments of contour 1 of glyph /a is 2147483647, more than"},
        {"/a\n99999\n1\nl 0 0\n", 2, "the number of contours of glyph /a is 99999, more than"},
        {"/a 1 1 l 0 0\n\n9\n", 3, "expected a glyph '/NAME', found '9'"},
        {"\n\n", 0, "no glyphs"},
    };
    for (const Case& c : cases) {
        const std::string path = WriteTemp("bad.ppf", c.text);
        ExpectInputError([&] { LoadFont(path, {}); }, c.line, c.part);
    }
    ExpectInputError([] { LoadFont("/nonexistent/x.ppf", {"t.t3d", 4}); }, 4, "unable to open");
}

TEST(Text3dEncoding, ParsesCodes) {
    const Encoding e = ParseEncoding("e", "\n65/A\n  66 / B  \r\n65/Aprime\n");
    EXPECT_EQ(e.names['A'], "Aprime");  // a later line wins
    EXPECT_EQ(e.names['B'], "B");
    EXPECT_TRUE(e.names['C'].empty());
}

TEST(Text3dEncoding, ErrorsNameFileAndLine) {
    struct Case {
        const char* text;
        int line;
        const char* part;
    } cases[] = {
        {"65/A\n66 B\n", 2, "expected 'CODE/NAME', found '66 B'"},
        {"65/A\n\n/B\n", 3, "expected 'CODE/NAME'"},
        {"300/x\n", 1, "character code 300 is not a byte value"},
        {"-1/x\n", 1, "is not a byte value"},
        {"65/\n", 1, "glyph name missing"},
        {"65/a b\n", 1, "contains white space"},
        {"  \n", 0, "no character codes"},
    };
    for (const Case& c : cases) {
        const std::string path = WriteTemp("bad.ppe", c.text);
        ExpectInputError([&] { LoadEncoding(path, {}); }, c.line, c.part);
    }
}

TextCommand Command(TextCommand::Kind kind, std::vector<double> numbers, std::string text = {},
                    int line = 1) {
    return {kind, std::move(numbers), std::move(text), FileLoc{"t.t3d", line}};
}

using K = TextCommand::Kind;

// The settings of scn_csgdemo's text, with a scale that tells the axes apart and vectors that
// are not unit length.
TextShape Settings() {
    TextShape t;
    t.commands = {Command(K::Spacing, {0.1}), Command(K::Orientation, {0, 0, -2, 0, 3, 0, 5, 0, 0}),
                  Command(K::Scale, {2, 3, 0.5}), Command(K::Font, {}, kFont),
                  Command(K::Encoding, {}, kEncoding)};
    return t;
}

TextShape At(const std::string& text, int line = 9) {
    TextShape t;
    t.commands = {Command(K::At, {1, 2, 3}, text, line)};
    return t;
}

TEST(TextLayout, AdvancesByWidthAndSpacing) {
    TextContext ctx;
    TextShape text = Settings();
    text.commands.push_back(At("AB C/bar/E").commands[0]);
    const std::vector<GlyphPrism> g = BuildText(text, &ctx);
    ASSERT_EQ(g.size(), 5u);
    const char* names[] = {"square", "frame", "dome", "bar", "bar"};
    // Square, frame and dome are 1 wide, the bar's largest x is 0.5, a blank is 0.5; the text
    // runs along -z in steps of scale x (2) times (width + spacing).
    const double z[] = {3.0, 0.8, -2.6, -4.8, -6.0};
    for (int i = 0; i < 5; ++i) {
        EXPECT_EQ(g[i].outline->name, names[i]);
        ExpectVecNear(g[i].origin, Vec3(1, 2, z[i]), 1e-12);
    }
    // Glyph x runs along the direction, y along up, depth along +x.
    ExpectVecNear(g[0].origin + g[0].frame * Vec3(1, 1, 0.5), Vec3(1.5, 5, 1), 1e-12);
    const Bounds3 b = GlyphBounds(g[0]);
    ExpectVecNear(b.lower, Vec3(1, 2, 1), 1e-12);
    ExpectVecNear(b.upper, Vec3(1.5, 5, 3), 1e-12);
    const Bounds3 bar = GlyphBounds(g[3]);  // reaches back before its pen position
    EXPECT_NEAR(bar.upper.z, -4.8 + 0.5, 1e-12);
    EXPECT_NEAR(bar.lower.y, 2.0, 1e-12);
    EXPECT_NEAR(bar.upper.y, 8.0, 1e-12);
}

TEST(TextLayout, SettingsCarryOverToLaterTextObjects) {
    TextContext ctx;
    EXPECT_TRUE(BuildText(Settings(), &ctx).empty());
    ASSERT_EQ(BuildText(At("a"), &ctx).size(), 1u);
    EXPECT_EQ(ctx.fonts.size(), 1u);
    TextContext fresh;
    ExpectInputError([&] { BuildText(At("a"), &fresh); }, 9, "AT before any ORIENTATION");
}

TEST(TextLayout, Errors) {
    TextContext ctx;
    BuildText(Settings(), &ctx);
    ExpectInputError([&] { BuildText(At("AZ"), &ctx); }, 9,
                     "character 'Z' (code 90) is not in the encoding file");
    ExpectInputError([&] { BuildText(At("A/nothing/"), &ctx); }, 9,
                     "no glyph 'nothing' in the font file");
    ExpectInputError([&] { BuildText(At("A/bar"), &ctx); }, 9, "no '/' closes the glyph name");
    auto expectError = [](TextCommand cmd, const std::string& part) {
        const int line = cmd.loc.line;
        TextShape t;
        t.commands = {std::move(cmd)};
        TextContext c;
        ExpectInputError([&] { BuildText(t, &c); }, line, part);
    };
    expectError(Command(K::Orientation, {1, 0, 0, 0, 0, 0, 0, 0, 1}, {}, 3),
                "the up vector is a null vector");
    expectError(Command(K::Orientation, {1, 0, 0, 0, 1, 0, 1, 1, 0}, {}, 3), "linearly dependent");
    expectError(Command(K::Scale, {1, 0, 1}, {}, 4), "must not be zero");
    expectError(Command(K::Font, {}, "/nonexistent.ppf", 5), "unable to open FONT");
}

// Two glyph crossings per line that meets the box; compares t and normals.
void ExpectSameAsBox(const GlyphPrism& g, const Box& box, int rays) {
    std::mt19937 gen(3);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<GlyphCrossing> c;
    int hits = 0;
    for (int i = 0; i < rays; ++i) {
        const Vec3 org = box.center + 3.0 * box.halfSize * Vec3(u(gen), u(gen), u(gen));
        const Vec3 target = box.center + 1.2 * box.halfSize * Vec3(u(gen), u(gen), u(gen));
        const Ray ray{org, glm::normalize(target - org)};
        const Roots r = BoxRoots(box, ray);
        GlyphCrossings(g, ray, &c);
        if (r.count == 2 && r.t[1] - r.t[0] < 1e-6) continue;  // grazing an edge
        ASSERT_EQ(c.size(), static_cast<size_t>(r.count)) << i;
        for (int k = 0; k < r.count; ++k) {
            EXPECT_NEAR(c[k].t, r.t[k], 1e-9);
            EXPECT_EQ(c[k].entering, k == 0);
            ExpectVecNear(c[k].normal, BoxNormal(box, ray.org + r.t[k] * ray.dir), 1e-9);
        }
        hits += r.count / 2;
    }
    EXPECT_GT(hits, rays / 4);
}

TEST(TextGlyph, SquareIsABox) {
    TextContext ctx;
    TextShape text = Settings();
    text.commands.push_back(At("A").commands[0]);
    const GlyphPrism g = BuildText(text, &ctx).at(0);
    ExpectSameAsBox(g, Box{Vec3(1.25, 3.5, 2), Vec3(0.25, 1.5, 1)}, 2000);

    const GlyphPrism unit = Prism("square", 1.0);
    GlyphHit h;
    ASSERT_TRUE(GlyphNearestHit(unit, {Vec3(0.5, 0.5, -2), Vec3(0, 0, 1)}, 0, 1e30, false, &h));
    EXPECT_DOUBLE_EQ(h.t, 2.0);
    EXPECT_EQ(h.normal, Vec3(0, 0, -1));  // front face
    ASSERT_TRUE(GlyphNearestHit(unit, {Vec3(0.5, 0.5, 3), Vec3(0, 0, -1)}, 0, 1e30, false, &h));
    EXPECT_DOUBLE_EQ(h.t, 2.0);
    EXPECT_EQ(h.normal, Vec3(0, 0, 1));  // back face
    ASSERT_TRUE(GlyphNearestHit(unit, {Vec3(-1, 0.5, 0.5), Vec3(1, 0, 0)}, 0, 1e30, false, &h));
    EXPECT_DOUBLE_EQ(h.t, 1.0);
    EXPECT_EQ(h.normal, Vec3(-1, 0, 0));  // side wall
    ASSERT_TRUE(GlyphNearestHit(unit, {Vec3(0.5, 0.3, 0.5), Vec3(0, 1, 0)}, 0, 1e30, false, &h));
    EXPECT_DOUBLE_EQ(h.t, 0.7);
    EXPECT_EQ(h.normal, Vec3(0, 1, 0));  // leaving from inside
    EXPECT_FALSE(GlyphNearestHit(unit, {Vec3(-1, 0.5, 0.5), Vec3(1, 0, 0)}, 0, 0.9, false, &h));
    EXPECT_FALSE(GlyphNearestHit(unit, {Vec3(0.5, 0.5, 2), Vec3(1, 0, 0)}, 0, 1e30, false, &h));
}

TEST(TextGlyph, RaysThroughTheHoleMiss) {
    for (const char* name : {"frame", "ring"}) {
        SCOPED_TRACE(name);
        const GlyphPrism g = Prism(name, 0.5);
        std::vector<GlyphCrossing> c;
        GlyphCrossings(g, {Vec3(0.5, 0.5, -1), Vec3(0, 0, 1)}, &c);
        EXPECT_TRUE(c.empty());
        GlyphCrossings(g, {Vec3(0.5, 0.5, -1), glm::normalize(Vec3(0.01, 0.02, 1))}, &c);
        EXPECT_TRUE(c.empty());
        GlyphCrossings(g, {Vec3(0.1, 0.5, -1), Vec3(0, 0, 1)}, &c);
        ASSERT_EQ(c.size(), 2u);
        EXPECT_DOUBLE_EQ(c[0].t, 1.0);
        EXPECT_DOUBLE_EQ(c[1].t, 1.5);
        // Across: outer wall, into the hole, out of it, outer wall.
        GlyphCrossings(g, {Vec3(-1, 0.5, 0.25), Vec3(1, 0, 0)}, &c);
        ASSERT_EQ(c.size(), 4u);
        const double x[] = {0, 0.25, 0.75, 1};
        for (int k = 0; k < 4; ++k) {
            EXPECT_NEAR(c[k].t, 1 + x[k], 1e-8);
            EXPECT_EQ(c[k].entering, k % 2 == 0);
            ExpectVecNear(c[k].normal, Vec3(k % 2 == 0 ? -1 : 1, 0, 0), 1e-6);
        }
    }
}

TEST(TextGlyph, CubicWallHitsTheCurve) {
    // The dome's arch from (1,0) over controls (1,1), (0,1) to (0,0), under the frame
    // diag(2, 3, 1): aim at curve points from outside, slanted in depth.
    const GlyphPrism g =
        Prism("dome", 1.0, glm::dmat3(Vec3(2, 0, 0), Vec3(0, 3, 0), Vec3(0, 0, 1)));
    for (double u = 0.05; u < 1.0; u += 0.1) {
        const double s = 1 - u;
        const Vec2 p(s * s * s + 3 * s * s * u, 3 * s * u);
        const Vec2 dp(-6 * s * u, 3 * (s - u));
        const Vec3 world(2 * p.x, 3 * p.y, 0.4);
        const Vec3 out = glm::normalize(Vec3(3 * dp.y, -2 * dp.x, 0));  // world tangent turned
        const Vec3 dir = glm::normalize(-out + Vec3(0.2, -0.1, 0.3));
        GlyphHit h;
        ASSERT_TRUE(GlyphNearestHit(g, {world - 1.5 * dir, dir}, 1e-9, 1e30, false, &h)) << u;
        EXPECT_NEAR(h.t, 1.5, 1e-10) << u;
        ExpectVecNear(h.normal, out, 1e-9);
    }
}

// The same outline with every cubic split into many lines, for an independent answer.
GlyphOutline Polyline(const GlyphOutline& g) {
    GlyphOutline out = g;
    for (auto& contour : out.contours) {
        std::vector<GlyphSegment> lines;
        for (const GlyphSegment& s : contour) {
            const int n = s.cubic ? 2000 : 1;
            for (int i = 0; i < n; ++i) {
                auto at = [&](double u) {
                    const double v = 1 - u;
                    return v * v * v * s.p[0] + 3 * v * v * u * s.p[1] + 3 * v * u * u * s.p[2] +
                           u * u * u * s.p[3];
                };
                GlyphSegment line;
                line.p[0] = at(double(i) / n);
                line.p[3] = at(double(i + 1) / n);
                line.p[1] = line.p[0] + (line.p[3] - line.p[0]) / 3.0;
                line.p[2] = line.p[3] - (line.p[3] - line.p[0]) / 3.0;
                lines.push_back(line);
            }
        }
        contour = lines;
    }
    return out;
}

// Random lines through the glyph cross it where they cross its fine polyline.
void ExpectMatchesPolyline(GlyphPrism g) {
    SCOPED_TRACE(g.outline->name);
    GlyphPrism fine = g;
    fine.outline = std::make_shared<GlyphOutline>(Polyline(*g.outline));
    const Bounds3 b = GlyphBounds(g);
    const Vec3 size = b.upper - b.lower;
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<GlyphCrossing> exact, approx;
    int compared = 0;
    for (int i = 0; i < 400; ++i) {
        const Vec3 a = b.lower + size * Vec3(u(gen), u(gen), u(gen));
        const Vec3 c = b.lower + size * Vec3(u(gen), u(gen), u(gen));
        const Ray ray{a - 2.0 * (c - a), glm::normalize(c - a)};
        GlyphCrossings(g, ray, &exact);
        GlyphCrossings(fine, ray, &approx);
        ASSERT_EQ(exact.size() % 2, 0u);
        bool nearTangent = exact.size() != approx.size();
        for (size_t k = 1; k < exact.size(); ++k)
            nearTangent |= exact[k].t - exact[k - 1].t < 1e-3 * glm::length(size);
        if (nearTangent) continue;
        for (size_t k = 0; k < exact.size(); ++k) {
            EXPECT_NEAR(exact[k].t, approx[k].t, 1e-5 * glm::length(size)) << i;
            EXPECT_GT(glm::dot(exact[k].normal, approx[k].normal), 0.999) << i;
        }
        ++compared;
    }
    EXPECT_GT(compared, 300);
}

TEST(TextGlyph, CubicWallsMatchAFinePolyline) {
    for (const char* name : {"dome", "ring"}) ExpectMatchesPolyline(Prism(name, 0.3));
}

// Rays from points on the surface: outward they find no hit near zero (none at all on convex
// glyphs), inward they always find the way out.
TEST(TextGlyph, RaysLeavingTheSurfaceDoNotHitItAgain) {
    for (const char* name : {"square", "dome", "frame", "ring"}) {
        SCOPED_TRACE(name);
        const bool convex = std::string(name) == "square" || std::string(name) == "dome";
        const GlyphPrism g =
            Prism(name, 0.3, glm::dmat3(Vec3(0.8, 0.6, 0), Vec3(-0.6, 0.8, 0), Vec3(0, 0, 1)));
        std::mt19937 gen(11);
        std::uniform_real_distribution<double> u(-1, 1);
        std::vector<GlyphCrossing> c;
        int tested = 0;
        for (int i = 0; i < 3000; ++i) {
            const Vec3 org = Vec3(0.2, 0.7, 0.15) + 2.0 * Vec3(u(gen), u(gen), u(gen));
            const Vec3 target =
                Vec3(0.1, 0.7, 0.15) + Vec3(0.6 * u(gen), 0.6 * u(gen), 0.1 * u(gen));
            GlyphCrossings(g, {org, glm::normalize(target - org)}, &c);
            for (const GlyphCrossing& x : c) {
                const Vec3 p = org + x.t * glm::normalize(target - org);
                const Vec3 d = glm::normalize(Vec3(u(gen), u(gen), u(gen)));
                const double side = glm::dot(d, x.normal);
                if (std::fabs(side) < 0.05) continue;
                for (bool fromSurface : {true, false}) {
                    GlyphHit h;
                    const bool hit =
                        GlyphNearestHit(g, {p, d}, fromSurface ? 0.0 : 1e-9, 1e30, fromSurface, &h);
                    EXPECT_FALSE(hit && side > 0 && convex) << i << " t " << h.t;
                    EXPECT_TRUE(hit || side > 0) << i;
                    EXPECT_TRUE(!hit || h.t > 1e-7) << i << " t " << h.t;
                }
                ++tested;
            }
        }
        EXPECT_GT(tested, 1000);
    }
}

TEST(TextGlyph, FlatTextIsHitOnceFacingTheRay) {
    const GlyphPrism g = Prism("square", 0.0);
    GlyphHit h;
    ASSERT_TRUE(GlyphNearestHit(g, {Vec3(0.5, 0.5, 2), Vec3(0, 0, -1)}, 0, 1e30, false, &h));
    EXPECT_DOUBLE_EQ(h.t, 2.0);
    EXPECT_EQ(h.normal, Vec3(0, 0, 1));
    EXPECT_FALSE(GlyphNearestHit(g, {Vec3(0.5, 0.5, 0), Vec3(0, 0, 1)}, 0, 1e30, true, &h));
}

fs::path SharedDir() {
    if (const char* env = std::getenv("SFFTRACE_SHARED")) return env;
    return kRepo.parent_path() / "shared";
}

// csg.t3d's commands, read here rather than by the SFF reader to test this module alone.
TextShape ReadCommandFile(const fs::path& path) {
    TextShape text;
    std::ifstream in(path);
    std::string line;
    for (int number = 1; std::getline(in, line) && line.find_first_not_of(" \t\r") != line.npos;
         ++number) {
        std::istringstream words(line);
        std::string word;
        words >> word;
        for (char& c : word) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
        const std::map<std::string, std::pair<K, int>> kinds = {
            {"SPACING", {K::Spacing, 1}},   {"ORIENTATION", {K::Orientation, 9}},
            {"SCALE", {K::Scale, 3}},       {"FONT", {K::Font, 0}},
            {"ENCODING", {K::Encoding, 0}}, {"AT", {K::At, 3}}};
        const auto [kind, count] = kinds.at(word);
        std::vector<double> numbers(count);
        for (double& v : numbers) words >> v;
        std::string rest;
        std::getline(words >> std::ws, rest);
        if (kind == K::At) rest = rest.substr(1, rest.rfind('"') - 1);
        if (kind == K::Font || kind == K::Encoding) rest = (path.parent_path() / rest).string();
        text.commands.push_back(Command(kind, numbers, rest, number));
    }
    return text;
}

TEST(TextCsgDemo, RealFontsLayOutTheScene) {
    const fs::path file = SharedDir() / "scenes/csg.t3d";
    if (!fs::exists(file))
        GTEST_SKIP() << "no " << file << " (set SFFTRACE_SHARED to the shared folder)";
    TextContext ctx;
    const std::vector<GlyphPrism> g = BuildText(ReadCommandFile(file), &ctx);
    const Vec3 eye(5, 2, 2);  // scn_csgdemo's camera
    // "Antonio Costa", "/copyright/1992", "INESCn".
    ASSERT_EQ(g.size(), 12u + 5u + 6u);
    EXPECT_EQ(g[0].outline->name, "A");
    EXPECT_EQ(g[12].outline->name, "copyright");
    ExpectVecNear(g[0].origin, Vec3(1.25, 1.5, 1.6), 1e-12);
    const double advance = 0.4 * (g[0].outline->upper.x + 0.1);
    ExpectVecNear(g[1].origin, Vec3(1.25, 1.5, 1.6 - advance), 1e-12);
    ExpectVecNear(g[12].origin, Vec3(1.1, -0.85, 1.1), 1e-12);
    ExpectVecNear(g[17].origin, Vec3(1.1, -1.3, 1.1), 1e-12);
    EXPECT_DOUBLE_EQ(g[0].depth, 0.2);
    EXPECT_DOUBLE_EQ(g[12].depth, 0.1);
    for (const GlyphPrism& glyph : g) ExpectMatchesPolyline(glyph);
    // Seen from the camera, some rays hit every glyph, always an even number of times.
    std::vector<GlyphCrossing> c;
    for (const GlyphPrism& glyph : g) {
        const Bounds3 b = GlyphBounds(glyph);
        int hits = 0;
        for (int i = 0; i <= 20; ++i)
            for (int j = 0; j <= 20; ++j) {
                const Vec3 target = b.lower + (b.upper - b.lower) * Vec3(0.5, i / 20.0, j / 20.0);
                GlyphCrossings(glyph, {eye, glm::normalize(target - eye)}, &c);
                EXPECT_EQ(c.size() % 2, 0u);
                hits += !c.empty();
            }
        EXPECT_GT(hits, 10) << glyph.outline->name;
    }
}

}  // namespace
}  // namespace sfft
