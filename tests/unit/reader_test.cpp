#include "sff/reader.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <random>

#include "sff/lexer.h"

namespace sfft {
namespace {

const char* kHeader =
    "title\n"
    "0 0 10\n"
    "0 0 0\n"
    "0 1 0\n"
    "30 30\n"
    "Colors\n"
    "0.1 0.2 0.3\n"
    "0.1 0.1 0.1\n";

Scene Read(const std::string& body, TextureMode mode = TextureMode::Auto, Warnings* w = nullptr) {
    Warnings local;
    ReaderOptions options;
    options.textures = mode;
    return ReadSffText("t.sff", std::string(kHeader) + body, "", options, w ? w : &local);
}

std::string ErrorOf(const std::string& body, TextureMode mode = TextureMode::Auto) {
    try {
        Read(body, mode);
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

const char* kLightsAndSurfaces =
    "Lights\n1 0 10 10 1 1 1\n\n"
    "Surfaces\n1 1 0 0 0.8 0.8 0.8 0 0 0 0 0 0 0 0\n\n";

// The reader reserves room for an object per line left when the Objects section starts.
TEST(Reader, LinesLeftCountsTheLinesFromTheReadPosition) {
    Warnings warnings;
    SffLexer lex("t.sff", "1 2\n3\n\n4", &warnings);
    EXPECT_EQ(lex.LinesLeft(), 4u);
    lex.Number("A", 0, 9);
    lex.Number("B", 0, 9);
    EXPECT_EQ(lex.LinesLeft(), 4u);  // still on the first line
    lex.Number("C", 0, 9);
    EXPECT_EQ(lex.LinesLeft(), 3u);
    lex.Number("D", 0, 9);
    EXPECT_EQ(lex.LinesLeft(), 1u);
}

TEST(Reader, ViewColoursLightsSurfaces) {
    const Scene s = Read(std::string(kLightsAndSurfaces) + "Objects\n1 1 1 0 0 0 2\n");
    EXPECT_EQ(s.camera.eye, Vec3(0, 0, 10));
    EXPECT_DOUBLE_EQ(s.background.b, 0.3);
    ASSERT_EQ(s.lights.size(), 1u);
    ASSERT_EQ(s.surfaces.size(), 1u);
    EXPECT_DOUBLE_EQ(s.surfaces[0].phong, 3.0);  // n < 3 is raised to 3
    ASSERT_EQ(s.objects.size(), 1u);
    EXPECT_DOUBLE_EQ(std::get<SphereShape>(s.objects[0].shape).radius, 2.0);
}

TEST(Reader, RecordsWrapOverLinesAndTrailingTextIsIgnored) {
    const Scene s = Read(std::string(kLightsAndSurfaces) +
                         "Objects\n1 1 1\n 0 0 0\n 2 - a sphere\n2 1 1 0 0 0 1 2 3 extra words\n");
    ASSERT_EQ(s.objects.size(), 2u);
    EXPECT_EQ(std::get<BoxShape>(s.objects[1].shape).halfSize, Vec3(1, 2, 3));
}

TEST(Reader, CommentLinesAfterRecords) {
    const Scene s = Read(
        "Lights\n1 0 10 10 1 1 1\n# a comment\n\nSurfaces\n"
        "1 1 0 0 0.8 0.8 0.8 0 0 0 0 0 0 0 0\n\nObjects\n1 1 1 0 0 0 2\n");
    EXPECT_EQ(s.lights.size(), 1u);
}

TEST(Reader, CrlfAndBlankLinesWithSpaces) {
    const Scene s = Read(
        "Lights\r\n1 0 10 10 1 1 1\r\n   \r\nSurfaces\r\n"
        "1 1 0 0 0.8 0.8 0.8 0 0 0 0 0 0 0 0\r\n \t\r\nObjects\r\n1 1 1 0 0 0 2\r\n");
    EXPECT_EQ(s.objects.size(), 1u);
}

TEST(Reader, MissingEmptyLineBeforeHeaderWarns) {
    Warnings w;
    const Scene s = Read(
        "Lights\n1 0 10 10 1 1 1\nSurfaces\n"
        "1 1 0 0 0.8 0.8 0.8 0 0 0 0 0 0 0 0\nObjects\n1 1 1 0 0 0 2\n",
        TextureMode::Auto, &w);
    EXPECT_EQ(s.surfaces.size(), 1u);
    ASSERT_EQ(w.All().size(), 2u);
    EXPECT_NE(w.All()[0].find("t.sff:11: warning: 'Surfaces'"), std::string::npos) << w.All()[0];
}

TEST(Reader, LightTypes) {
    const Scene s = Read(
        "Lights\n1 0 10 10 -1 1 1\n2 0 10 0 1 1 1 0 -1 0 30 2\n3 5 5 5 1 1 1 0.5 8\n"
        "4 1 2 3 1 1 1 1 0 0 0 1 0 4 0\n\n"
        "Surfaces\n2 1 1 1 0.5 0.5 0.5 0 0 0 0 0 0\n\nObjects\n1 1 1 0 0 0 2\n");
    ASSERT_EQ(s.lights.size(), 4u);
    EXPECT_FALSE(s.lights[0].attenuated[0]);
    EXPECT_TRUE(s.lights[0].attenuated[1]);
    EXPECT_EQ(s.lights[1].type, LightType::Spot);
    EXPECT_DOUBLE_EQ(s.lights[1].direction.y, -1.0);
    EXPECT_DOUBLE_EQ(s.lights[2].radius, 0.5);
    EXPECT_EQ(s.lights[3].samples1, 4);
    // Strauss surface: Kd = 1 - s^3, Ks = 1 - Kd, n = 9 / (1e-4 + 3 - 1.5).
    EXPECT_DOUBLE_EQ(s.surfaces[0].diffuse.r, 1.0 - 0.125);
    EXPECT_NEAR(s.surfaces[0].phong, 9.0 / 1.5001, 1e-12);
}

TEST(Reader, SurfaceFlagsAndClamps) {
    const Scene s = Read(
        "Lights\n\nSurfaces\n1 -1 -0.5 0.2 0.5 0.5 0.5 0.99 0.99 0.99 20 0.5 "
        "0.99 0 0\n\nObjects\n1 1 1 0 0 0 2\n");
    const Surface& f = s.surfaces[0];
    EXPECT_TRUE(f.emitter);
    EXPECT_TRUE(f.noshadow);
    EXPECT_DOUBLE_EQ(f.color.g, 0.5);
    EXPECT_DOUBLE_EQ(f.specular.r, 0.95);
    EXPECT_DOUBLE_EQ(f.transparent.r, 0.95);
    EXPECT_DOUBLE_EQ(f.diffuseFactor.r, 1.0 - (1.0 - 3.0 / 20.0) * 0.5);
}

TEST(Reader, InlinePolygonBlockSharingVertices) {
    const Scene s = Read(std::string(kLightsAndSurfaces) +
                         "Objects\n5 1 1 10 0 0 2 2 2 -\n4 1 2 3 4\n3 1 3 5\n\n"
                         "0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 2 0\n\n1 1 1 0 0 0 2\n");
    ASSERT_EQ(s.objects.size(), 2u);
    const auto& block = std::get<PolygonBlock>(s.objects[0].shape);
    ASSERT_EQ(block.polygons.size(), 2u);
    EXPECT_EQ(block.vertices[2], Vec3(12, 2, 0));  // value * scale + origin
    EXPECT_EQ(block.polygons[1][2], 4);
    EXPECT_EQ(block.polygonLocs[1].line, 18);
}

TEST(Reader, TrianglesWithPerVertexSurfaces) {
    const Scene s = Read(std::string(kLightsAndSurfaces) +
                         "Objects\n6 0 1 0 0 0 1 1 1 -\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1 "
                         "1 1 1\n\n");
    const auto& block = std::get<TriangleBlock>(s.objects[0].shape);
    EXPECT_TRUE(block.perVertexSurfaces);
    ASSERT_EQ(block.triangles.size(), 1u);
    EXPECT_EQ(block.triangles[0].position[1], Vec3(1, 0, 0));
}

TEST(Reader, CsgListTransformAndObjectNumbering) {
    const Scene s = Read(std::string(kLightsAndSurfaces) +
                         "Objects\n66 0 0 0 1\n1 1 1 0 0 0 1\n66 1\n2 1 1 0 0 0 1 1 1\n66 2\n"
                         "67 0 1 1\n4 1 1 0 0 0 1 0 1 0 1\n4 1 1 0 2 0 1 0 3 0 1\n67 1\n"
                         "65 0 2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1\n");
    ASSERT_EQ(s.objects.size(), 6u);
    const auto& csg = std::get<CsgShape>(s.objects[0].shape);
    EXPECT_EQ(csg.op, CsgOp::Difference);
    EXPECT_EQ(csg.left, std::vector<int>{1});
    EXPECT_EQ(csg.right, std::vector<int>{2});
    EXPECT_EQ(s.objects[0].surface, -1);  // inherit
    EXPECT_EQ(std::get<ListShape>(s.objects[3].shape).members.size(), 2u);
    EXPECT_EQ(s.roots, (std::vector<int>{0, 3}));
    // objref 0 = the most recent scene object: the list's last member, not the list.
    EXPECT_FALSE(s.objects[3].transform.has_value());
    ASSERT_TRUE(s.objects[5].transform.has_value());
    EXPECT_DOUBLE_EQ(s.objects[5].transform->m[1][1], 2.0);
}

TEST(Reader, TexturesSectionAutoDetectedAndEndLineIgnored) {
    const std::string objects = std::string(kLightsAndSurfaces) + "Objects\n1 1 1 0 0 0 2\n\n";
    const Scene with = Read(objects + "Textures\n1 1 1 0 0 0.37 0 1 0 0 0 0 1 0 0 0 0 1 1\n");
    ASSERT_EQ(with.textures.size(), 1u);
    EXPECT_EQ(with.textures[0].type, TextureType::Checker);
    EXPECT_EQ(with.objects[0].textures, std::vector<int>{0});
    const Scene logoLike = Read(objects + "End\nAuthor / 1990\n");
    EXPECT_TRUE(logoLike.textures.empty());
    const Scene none =
        Read(objects + "Textures\n1 1 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 1\n", TextureMode::None);
    EXPECT_TRUE(none.textures.empty());
}

TEST(Reader, NumbersReadAsStrtodReadsThem) {
    // The fast path (from_chars) and strtod's fallback must agree with strtod on every form.
    for (const char* number : {"1.5", "-0.25", "+1.5", "0x1p3", "1e-310", "4.9e-324",
                               "1.000000000000000055511151231257827", "12345.678901234567890123",
                               ".5", "5.", "-.5e+2", "0.1E-2", "007", "2.2250738585072011e-308"}) {
        const Scene s =
            Read(std::string(kLightsAndSurfaces) + "Objects\n1 1 1 " + number + " 0 0 2\n");
        EXPECT_EQ(std::get<SphereShape>(s.objects[0].shape).center.x, std::strtod(number, nullptr))
            << number;
    }
    EXPECT_NE(ErrorOf(std::string(kLightsAndSurfaces) + "Objects\n1 1 1 1e400 0 0 2\n")
                  .find("'1e400' is not a finite number"),
              std::string::npos);
}

// Short decimals (up to 15 digits, no exponent) are read as an integer over a power of ten;
// every such number, and each longer one the general readers take, must be strtod's double.
// "1.2.3" in a triangle: rtrace's fscanf reads 1.2 and .3 and goes on; sfftrace says so with
// rtrace words, and refuses it with its own options (strict numbers).
TEST(Reader, GluedNumbersWarnOrFail) {
    const std::string body = std::string(kLightsAndSurfaces) +
                             "Objects\n"
                             "6 1 1 0 0 0 1 1 1 -\n"
                             "0 0 0 0 0 1\n"
                             "1 0 0 0 0 1\n"
                             "0 1.2.3 0 0 1\n\n\n";
    Warnings warnings;
    ReaderOptions options;
    const Scene scene = ReadSffText("t.sff", std::string(kHeader) + body, "", options, &warnings);
    const auto& block = std::get<TriangleBlock>(scene.objects[0].shape);
    EXPECT_DOUBLE_EQ(block.triangles[0].position[2].y, 1.2);
    EXPECT_DOUBLE_EQ(block.triangles[0].position[2].z, 0.3);
    ASSERT_EQ(warnings.All().size(), 1u);
    EXPECT_EQ(warnings.All()[0],
              "t.sff:19: warning: '1.2.3' is read as 1.2 and then what follows it, as rtrace "
              "reads it (a typing mistake?)");
    // Kept as location and message, formatted only to be shown.
    const Warning& warning = warnings.Entries()[0];
    EXPECT_EQ(warning.loc.file(), "t.sff");
    EXPECT_EQ(warning.loc.line, 19);
    EXPECT_EQ(warning.message.rfind("'1.2.3' is read as 1.2 ", 0), 0u) << warning.message;
    options.strict = true;
    try {
        ReadSffText("t.sff", std::string(kHeader) + body, "", options, &warnings);
        ADD_FAILURE() << "1.2.3 read with strict numbers";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()),
                  "t.sff:19: bad OBJECT (TRIANGLE) VERTEX Coord Y: '1.2.3' is not a number");
    }
}

TEST(Reader, ShortDecimalsReadAsStrtodReadsThem) {
    std::mt19937_64 random(7);
    std::string text;
    std::vector<std::string> numbers;
    for (int i = 0; i < 20000; ++i) {
        const int digits = 1 + static_cast<int>(random() % 18);
        std::string number = random() % 2 ? "-" : "";
        const int point = static_cast<int>(random() % (digits + 2)) - 1;  // -1: none
        for (int d = 0; d < digits; ++d) {
            if (d == point) number += '.';
            number += static_cast<char>('0' + random() % 10);
        }
        if (point == digits) number += '.';
        numbers.push_back(number);
        text += number + (i % 7 == 6 ? "\n" : " ");
    }
    SffLexer lex("t.sff", text, nullptr);
    for (const std::string& number : numbers) {
        const double read = lex.Number("N", -1e300, 1e300);
        const double expected = std::strtod(number.c_str(), nullptr);
        ASSERT_EQ(std::memcmp(&read, &expected, sizeof read), 0) << number;  // -0 included
    }
    // A short decimal that goes on (an exponent, another point) is not cut short.
    SffLexer more("t.sff", "12.5e2 1.5.5", nullptr);
    EXPECT_EQ(more.Number("N", -1e300, 1e300), 1250.0);
    EXPECT_EQ(more.Number("N", -1e300, 1e300), 1.5);
}

TEST(Reader, ErrorsNameFileLineAndField) {
    EXPECT_EQ(ErrorOf("Lights\n\nSurfaces\n1 1 0 0 0.5 0.5 0.5 0.5 0.5 0.5 301 0 0 0 0\n"),
              "t.sff:12: SURFACE SPECULARITY PHONG factor 301 is above 300");
    EXPECT_EQ(ErrorOf("Lights\n1 0 0 x 1 1 1\n"),
              "t.sff:10: bad LIGHT Z: expected a number, found 'x'");
    EXPECT_EQ(ErrorOf("Lights\n1 0 0 nan 1 1 1\n"),
              "t.sff:10: bad LIGHT Z: 'nan' is not a finite number");
    EXPECT_EQ(ErrorOf("Lights\n9 0 0 0 1 1 1\n"),
              "t.sff:10: invalid LIGHT ID 9 (types are 1 to 4)");
    EXPECT_EQ(ErrorOf(std::string(kLightsAndSurfaces) + "Objects\n1 2 1 0 0 0 1\n"),
              "t.sff:16: OBJECT (SPHERE) SURFACE ID 2 is above 1");
    EXPECT_EQ(ErrorOf(std::string(kLightsAndSurfaces) + "Objects\n"),
              "t.sff:16: no OBJECTS: the Objects section is empty");
    EXPECT_EQ(ErrorOf("Lights\n\nSurfaces\n1 1 0 0 0.5 0.5"),
              "t.sff:12: unexpected end of file: expected SURFACE DIFFUSION Blue");
    EXPECT_EQ(ErrorOf(std::string(kLightsAndSurfaces) + "Objects\n4 1 1 0 0 0 1 0 1 0 2\n"),
              "t.sff:16: bad OBJECT (CONE) APEX Radius: 2 is larger than the base radius 1");
    EXPECT_EQ(
        ErrorOf(std::string(kLightsAndSurfaces) +
                "Objects\n5 1 1 0 0 0 1 1 1 -\n4 1 2 3 4\n\n0 0 0\n1 0 0\n1 1 0\n\n"),
        "t.sff:17: OBJECT (POLYGON) VERTEX ID 4 is beyond the block's 3 VERTEX Coordinates (not "
        "enough of them, or a wrong index)");
    EXPECT_EQ(
        ErrorOf(std::string(kLightsAndSurfaces) + "Objects\n5 1 1 0 0 0 1 1 1 nofile.dat\n"),
        "t.sff:16: unable to open POLYGON (nofile.dat): no such file beside the scene or in the "
        "working directory");
    EXPECT_EQ(ErrorOf(std::string(kLightsAndSurfaces) + "Objects\n66 0 0 0 0\n1 1 1 0 0 0 1\n"),
              "t.sff:16: incomplete CSG OBJECT(S): this CSG tree has no end");
}

// A record short of numbers on its line reads on into the next (as rtrace's fscanf does); when
// it then fails, the error names the record's line and what that line holds.
TEST(Reader, RecordShortOfNumbersFailsAtItsOwnLine) {
    const std::string objects = std::string(kLightsAndSurfaces) + "Objects\n";
    // The next surface's type, 2, is read as this one's metalness.
    EXPECT_EQ(ErrorOf("Lights\n\nSurfaces\n1 1 0 0 0.5 0.5 0.5 0.5 0.5 0.5 30\n"
                      "2 1 1 1 0.5 0.5 0.5 0 0 0 0 0 0\n"),
              "t.sff:12: SURFACE type 1 needs 15 numbers, line 12 has 11; reading on at line 13: "
              "SURFACE METALNESS factor 2 is above 1");
    EXPECT_EQ(ErrorOf(objects + "1 1 1 0 0 0\n\nEnd\n"),
              "t.sff:16: OBJECT (SPHERE) needs 7 numbers, line 16 has 6; reading on at line 18: "
              "bad OBJECT (SPHERE) Radius: expected a number, found 'End'");
    // A check of the whole record (its cone radii) names the record's line too.
    EXPECT_EQ(ErrorOf(objects + "4 1 1 0 0 0 1 0 2 0\n4 1 1 0 0 0 1 0 2 0 1\n"),
              "t.sff:16: OBJECT (CONE) needs 11 numbers, line 16 has 10; reading on at line 17: "
              "bad OBJECT (CONE) APEX Radius: 4 is larger than the base radius 1");
    // A data file name taken from the next line.
    EXPECT_EQ(ErrorOf(objects + "7 1 1\n1 1 1 0 0 0 1\n"),
              "t.sff:16: OBJECT (TEXT) needs 3 numbers and a file name, line 16 has no file name; "
              "reading on at line 17: unable to open TEXT (1): no such file beside the scene or "
              "in the working directory");
    // Records over several lines, as the SPD writes triangles, read on to the end of the file.
    EXPECT_EQ(ErrorOf(objects + "6 1 1 0 0 0 1 1 1 -\n0 0 0 0 0 1\n1 0 0 0 0 1\n"),
              "t.sff:17: OBJECT (TRIANGLE) triangle needs 18 numbers, line 17 has 6; reading on at "
              "line 18: unexpected end of file: expected OBJECT (TRIANGLE) VERTEX Coord X");
}

TEST(Reader, RecordErrorsOnTheRecordsOwnLineAreUnchanged) {
    const std::string objects = std::string(kLightsAndSurfaces) + "Objects\n";
    // A file that ends on the record's line, a word on it, a malformed number on a later line.
    EXPECT_EQ(ErrorOf(objects + "1 1 1 0 0\n"),
              "t.sff:16: unexpected end of file: expected OBJECT (SPHERE) CENTER Z");
    EXPECT_EQ(ErrorOf(objects + "1 1 1 0 0 x 1\n"),
              "t.sff:16: bad OBJECT (SPHERE) CENTER Z: expected a number, found 'x'");
    EXPECT_EQ(ErrorOf(objects + "1 1 1\n0 0 inf\n1\n"),
              "t.sff:17: bad OBJECT (SPHERE) CENTER Z: 'inf' is not a finite number");
    // A record that read on and ended does not take the blame for the next one's mistake.
    EXPECT_EQ(ErrorOf(objects + "6 1 1 0 0 0 1 1 1 -\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n\n"
                                "1 2 1 0 0 0 1\n"),
              "t.sff:21: OBJECT (SPHERE) SURFACE ID 2 is above 1");
    EXPECT_EQ(ErrorOf(objects + "1 1 1\n0 0 0\n1\n66 1\n"),
              "t.sff:19: CSG next (66 1) outside a CSG tree");
}

// A short record that takes the next record's first numbers skips the rest of that line, so the
// records after it are one off: it is warned of, and named first in any error that follows.
TEST(Reader, RecordThatSwallowsTheNextIsNamedInTheErrorsAfterIt) {
    const std::string surface = "1 1 0 0 0.8 0.8 0.8 0 0 0 0 0 0 0 0\n";
    // The example: the second of three surfaces swallows the third.
    EXPECT_EQ(ErrorOf("Lights\n\nSurfaces\n" + surface + "1 1 0 0 0.8 0.8 0.8 0 0 0 0\n" + surface +
                      "\nObjects\n1 3 1 0 0 0 1\n"),
              "t.sff:13: SURFACE type 1 needs 15 numbers, line 13 has 11; reading on at line 14 "
              "may have led to: t.sff:17: OBJECT (SPHERE) SURFACE ID 3 is above 2");
    // The eye point takes the look point's X, the look point the up vector, the up vector the
    // angles; the file ends before the up vector's Z.
    Warnings warnings;
    try {
        ReadSffText("t.sff", "title\n0 0\n0 0 0\n0 1 0\n30 30\n", "", ReaderOptions{}, &warnings);
        ADD_FAILURE() << "the view read";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()),
                  "t.sff:2: EYE POINT needs 3 numbers, line 2 has 2; reading on at line 3 may have "
                  "led to: t.sff:5: unexpected end of file: expected UP VECTOR Z");
    }
    ASSERT_EQ(warnings.Entries().size(), 1u);
    EXPECT_EQ(warnings.Entries()[0].ToString(),
              "t.sff:2: warning: EYE POINT needs 3 numbers, line 2 has 2: it read on into line 3, "
              "whose other numbers are skipped, as rtrace reads it (a number missing on line 2?)");
}

// Without an error after it, a swallowed record is only warned of; records that read on to the
// end of a line (the SPD's triangles over three lines) are not.
TEST(Reader, RecordThatSwallowsTheNextWarns) {
    Warnings warnings;
    const Scene s = Read(
        "Lights\n1 0 10 10 1 1\n1 0 -10 10 1 1 1\n\nSurfaces\n"
        "1 1 0 0 0.8 0.8 0.8 0 0 0 0 0 0 0 0\n\nObjects\n1 1 1 0 0 0\n"
        "1 1 1 2 0 1\n6 1 1 0 0 0 1 1 1 -\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n",
        TextureMode::Auto, &warnings);
    EXPECT_EQ(s.lights.size(), 1u);
    EXPECT_EQ(s.objects.size(), 2u);
    ASSERT_EQ(warnings.Entries().size(), 2u);
    EXPECT_EQ(warnings.Entries()[0].ToString(),
              "t.sff:10: warning: LIGHT (point) needs 7 numbers, line 10 has 6: it read on into "
              "line 11, whose other numbers are skipped, as rtrace reads it (a number missing on "
              "line 10?)");
    EXPECT_EQ(warnings.Entries()[1].loc.line, 17);
    EXPECT_NE(warnings.Entries()[1].message.find("OBJECT (SPHERE) needs 7 numbers"),
              std::string::npos);
}

// What a record's line holds is counted as the reader reads it: "2.5.5" is two numbers.
TEST(Reader, LexerNamesTheRecordThatReadOn) {
    SffLexer lex("t.sff", "1 2.5.5\n3 x\n", nullptr);
    lex.BeginRecord("RECORD", 1);
    lex.DescribeRecord("RECORD (long)", 5, "file name");
    for (int i = 0; i < 4; ++i) lex.Number("N", 0, 9);
    try {
        lex.Number("N", 0, 9);
        ADD_FAILURE() << "x read as a number";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()),
                  "t.sff:1: RECORD (long) needs 5 numbers and a file name, line 1 has 3; reading "
                  "on at line 2: bad N: expected a number, found 'x'");
    }
    // Advance ends the record: what fails later is said where it is.
    SffLexer ended("t.sff", "1\n2\nx\n", nullptr);
    ended.BeginRecord("RECORD", 2);
    ended.Number("N", 0, 9);
    ended.Number("N", 0, 9);
    ended.Advance();
    try {
        ended.Number("N", 0, 9);
        ADD_FAILURE() << "x read as a number";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), "t.sff:3: bad N: expected a number, found 'x'");
    }
}

TEST(Reader, TextCommandsKeepTheirWordsAndBlanks) {
    const Scene s = Read(std::string(kLightsAndSurfaces) +
                         "Objects\n7 1 1 -\nspacing 0.1\nSCALE 1 1 0.5\n"
                         "at 1 2 3 \"two  words\"\n\n1 1 1 0 0 0 1\n");
    ASSERT_EQ(s.objects.size(), 2u);
    const auto& text = std::get<TextShape>(s.objects[0].shape);
    ASSERT_EQ(text.commands.size(), 3u);
    EXPECT_EQ(text.commands[1].kind, TextCommand::Kind::Scale);
    EXPECT_EQ(text.commands[2].kind, TextCommand::Kind::At);
    EXPECT_EQ(text.commands[2].text, "two  words");
    EXPECT_EQ(text.commands[2].numbers, (std::vector<double>{1, 2, 3}));
}

TEST(Reader, SingularTextureMatrixNamesLikelyCause) {
    const std::string scene = std::string(kLightsAndSurfaces) +
                              "Objects\n1 1 1 0 0 0 2\n\nTextures\n"
                              "5 1 10 0 0 0 1 10 0 0 0 1 1 10 0 0 0 0 1 0 0.6 0.5 2 0.1 6 -\n";
    const std::string e = ErrorOf(scene);
    EXPECT_NE(e.find("t.sff:19: TEXTURE Matrix not invertible"), std::string::npos) << e;
    EXPECT_NE(e.find("one number too many"), std::string::npos) << e;
}

}  // namespace
}  // namespace sfft
