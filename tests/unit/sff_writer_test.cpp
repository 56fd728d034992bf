#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sff/lexer.h"
#include "sff/reader.h"
#include "sff/writer.h"

namespace sfft {
namespace {

namespace fs = std::filesystem;

// ---- Field-by-field comparison of two scenes ---------------------------------------------

// Collects the differences between two scenes as readable paths. Source locations, a text
// object's command file name and whether a texture was a record 64 are not compared: the
// writer changes them on purpose. File names compare by the file they name.
class SceneDiff {
  public:
    SceneDiff(const Scene& a, const Scene& b) : a_(a), b_(b) {
        Camera();
        Vec(a.background, b.background, "background");
        Vec(a.ambient, b.ambient, "ambient");
        if (Count(a.lights.size(), b.lights.size(), "lights"))
            for (size_t i = 0; i < a.lights.size(); ++i)
                Light(a.lights[i], b.lights[i], "lights[" + std::to_string(i) + "]");
        if (Count(a.surfaces.size(), b.surfaces.size(), "surfaces"))
            for (size_t i = 0; i < a.surfaces.size(); ++i)
                Surface(a.surfaces[i], b.surfaces[i], "surfaces[" + std::to_string(i) + "]");
        Members(a.roots, b.roots, "roots");
    }

    // Empty when the scenes are the same.
    std::string Report() const {
        std::string out;
        for (size_t i = 0; i < found_.size() && i < 12; ++i) out += found_[i] + "\n";
        return out;
    }

  private:
    void Same(bool same, const std::string& what) {
        if (!same) found_.push_back(what);
    }
    void Num(double a, double b, const std::string& what, double tolerance = 0.0) {
        Same(std::fabs(a - b) <= tolerance,
             what + ": " + FormatNumber(a) + " vs " + FormatNumber(b));
    }
    void Vec(const Vec3& a, const Vec3& b, const std::string& what, double tolerance = 0.0) {
        for (int c = 0; c < 3; ++c) Num(a[c], b[c], what + "." + "xyz"[c], tolerance);
    }
    template <class OptionalMatrix>  // std::optional or HeapOptional
    void Mat(const OptionalMatrix& a, const OptionalMatrix& b, const std::string& what) {
        Same(a.has_value() == b.has_value(), what + " present in one scene only");
        if (a && b)
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c)
                    Num(a->m[r][c], b->m[r][c],
                        what + "[" + std::to_string(r) + "][" + std::to_string(c) + "]");
    }
    void File(const std::string& a, const std::string& b, const std::string& what) {
        std::error_code ec;
        Same(fs::equivalent(a, b, ec), what + ": " + a + " vs " + b);
    }
    bool Count(size_t a, size_t b, const std::string& what) {
        Same(a == b, what + " count: " + std::to_string(a) + " vs " + std::to_string(b));
        return a == b;
    }
    template <typename T>
    void Equal(const T& a, const T& b, const std::string& what) {
        Same(a == b, what);
    }

    void Camera() {
        const sfft::Camera &a = a_.camera, &b = b_.camera;
        Vec(a.eye, b.eye, "camera.eye");
        Vec(a.look, b.look, "camera.look");
        Vec(a.up, b.up, "camera.up");
        Num(a.halfAngleX, b.halfAngleX, "camera.halfAngleX");
        Num(a.halfAngleY, b.halfAngleY, "camera.halfAngleY");
    }

    void Light(const sfft::Light& a, const sfft::Light& b, const std::string& at) {
        Equal(a.type, b.type, at + ".type");
        Vec(a.position, b.position, at + ".position");
        Vec(a.brightness, b.brightness, at + ".brightness");
        Equal(a.attenuated, b.attenuated, at + ".attenuated");
        // The reader normalises the spot direction, so reading it back may move it by an ulp.
        Vec(a.direction, b.direction, at + ".direction", 1e-15);
        Num(a.angle, b.angle, at + ".angle");
        Num(a.factor, b.factor, at + ".factor");
        Num(a.radius, b.radius, at + ".radius");
        Equal(a.samples, b.samples, at + ".samples");
        Vec(a.vector1, b.vector1, at + ".vector1");
        Vec(a.vector2, b.vector2, at + ".vector2");
        Equal(a.samples1, b.samples1, at + ".samples1");
        Equal(a.samples2, b.samples2, at + ".samples2");
    }

    void Surface(const sfft::Surface& a, const sfft::Surface& b, const std::string& at) {
        Equal(a.type, b.type, at + ".type");
        Equal(a.written, b.written, at + ".written");
        Vec(a.color, b.color, at + ".color");
        Equal(a.emitter, b.emitter, at + ".emitter");
        Equal(a.noshadow, b.noshadow, at + ".noshadow");
        Vec(a.diffuse, b.diffuse, at + ".diffuse");
        Vec(a.specular, b.specular, at + ".specular");
        Vec(a.transparent, b.transparent, at + ".transparent");
        Vec(a.metalness, b.metalness, at + ".metalness");
        Vec(a.diffuseFactor, b.diffuseFactor, at + ".diffuseFactor");
        Num(a.phong, b.phong, at + ".phong");
    }

    void Members(const std::vector<int>& a, const std::vector<int>& b, const std::string& at) {
        if (!Count(a.size(), b.size(), at)) return;
        for (size_t i = 0; i < a.size(); ++i)
            Object(a[i], b[i], at + "[" + std::to_string(i) + "]");
    }

    void Object(int ia, int ib, const std::string& path) {
        const sfft::Object &a = a_.objects.at(ia), &b = b_.objects.at(ib);
        const std::string at = path + " (object " + std::to_string(ia + 1) + ")";
        Equal(a.kind, b.kind, at + ".kind");
        if (a.kind != b.kind) return;
        Equal(a.surface, b.surface, at + ".surface");
        Num(a.refraction, b.refraction, at + ".refraction");
        Mat(a.transform, b.transform, at + ".transform");
        if (Count(a.textures.size(), b.textures.size(), at + ".textures"))
            for (size_t i = 0; i < a.textures.size(); ++i)
                Texture(a_.textures.at(a.textures[i]), b_.textures.at(b.textures[i]),
                        at + ".textures[" + std::to_string(i) + "]");
        std::visit(
            [&](const auto& shape) {
                using ShapeType = std::decay_t<decltype(shape)>;
                Shape(shape, std::get<ShapeType>(b.shape), at);
            },
            a.shape);
    }

    void Shape(const SphereShape& a, const SphereShape& b, const std::string& at) {
        Vec(a.center, b.center, at + ".center");
        Num(a.radius, b.radius, at + ".radius");
    }
    void Shape(const BoxShape& a, const BoxShape& b, const std::string& at) {
        Vec(a.center, b.center, at + ".center");
        Vec(a.halfSize, b.halfSize, at + ".halfSize");
    }
    void Shape(const ConeShape& a, const ConeShape& b, const std::string& at) {
        Vec(a.base, b.base, at + ".base");
        Num(a.baseRadius, b.baseRadius, at + ".baseRadius");
        Vec(a.apex, b.apex, at + ".apex");
        Num(a.apexRadius, b.apexRadius, at + ".apexRadius");
    }
    void Points(const std::vector<Vec3>& a, const std::vector<Vec3>& b, const std::string& at) {
        if (Count(a.size(), b.size(), at))
            for (size_t i = 0; i < a.size(); ++i)
                Vec(a[i], b[i], at + "[" + std::to_string(i) + "]");
    }
    void Shape(const PolygonBlock& a, const PolygonBlock& b, const std::string& at) {
        Points(a.vertices, b.vertices, at + ".vertices");
        Equal(a.polygons, b.polygons, at + ".polygons");
    }
    void Shape(const PatchBlock& a, const PatchBlock& b, const std::string& at) {
        Points(a.vertices, b.vertices, at + ".vertices");
        Equal(a.patches, b.patches, at + ".patches");
    }
    void Shape(const TriangleBlock& a, const TriangleBlock& b, const std::string& at) {
        Equal(a.perVertexSurfaces, b.perVertexSurfaces, at + ".perVertexSurfaces");
        if (!Count(a.triangles.size(), b.triangles.size(), at + ".triangles")) return;
        for (size_t i = 0; i < a.triangles.size(); ++i) {
            const TriangleRecord &ta = a.triangles[i], &tb = b.triangles[i];
            const std::string t = at + ".triangles[" + std::to_string(i) + "]";
            for (int v = 0; v < 3; ++v) {
                Vec(ta.position[v], tb.position[v], t + ".position");
                Vec(ta.normal[v], tb.normal[v], t + ".normal");
            }
            if (a.perVertexSurfaces) Equal(ta.surface, tb.surface, t + ".surface");
        }
    }
    void Shape(const TextShape& a, const TextShape& b, const std::string& at) {
        if (!Count(a.commands.size(), b.commands.size(), at + ".commands")) return;
        for (size_t i = 0; i < a.commands.size(); ++i) {
            const TextCommand &ca = a.commands[i], &cb = b.commands[i];
            const std::string c = at + ".commands[" + std::to_string(i) + "]";
            Equal(ca.kind, cb.kind, c + ".kind");
            Equal(ca.numbers, cb.numbers, c + ".numbers");
            if (ca.kind == TextCommand::Kind::Font || ca.kind == TextCommand::Kind::Encoding)
                File(ca.text, cb.text, c + ".text");
            else
                Equal(ca.text, cb.text, c + ".text");
        }
    }
    void Shape(const CsgShape& a, const CsgShape& b, const std::string& at) {
        Equal(a.op, b.op, at + ".op");
        Members(a.left, b.left, at + ".left");
        Members(a.right, b.right, at + ".right");
    }
    void Shape(const ListShape& a, const ListShape& b, const std::string& at) {
        Members(a.members, b.members, at + ".members");
    }

    void Texture(const sfft::Texture& a, const sfft::Texture& b, const std::string& at) {
        Equal(a.type, b.type, at + ".type");
        Mat(a.matrix, b.matrix, at + ".matrix");
        Equal(a.params, b.params, at + ".params");
        Equal(a.surface, b.surface, at + ".surface");
        Same(a.colorMap.has_value() == b.colorMap.has_value(), at + ".colorMap in one scene only");
        if (a.colorMap && b.colorMap) {
            File(a.colorMap->file, b.colorMap->file, at + ".colorMap.file");
            Points(a.colorMap->entries, b.colorMap->entries, at + ".colorMap.entries");
        }
        if (!a.imageFile.empty() || !b.imageFile.empty())
            File(a.imageFile, b.imageFile, at + ".imageFile");
    }

    const Scene &a_, &b_;
    std::vector<std::string> found_;
};

std::string Written(const Scene& scene) {
    std::ostringstream out;
    WriteSff(scene, out);
    return out.str();
}

Scene ReadText(const std::string& text, const std::string& baseDir = "",
               TextureMode mode = TextureMode::Auto) {
    Warnings warnings;
    ReaderOptions options;
    options.textures = mode;
    Scene scene = ReadSffText("written.sff", text, baseDir, options, &warnings);
    EXPECT_TRUE(warnings.All().empty()) << warnings.All().front();
    return scene;
}

// The written file reads back to the same scene both as sfftrace reads it by default and as
// rtrace t1 does (inline textures only).
void ExpectRoundTrip(const Scene& scene) {
    const std::string text = Written(scene);
    EXPECT_EQ(SceneDiff(scene, ReadText(text)).Report(), "") << text;
    EXPECT_EQ(SceneDiff(scene, ReadText(text, "", TextureMode::Inline)).Report(), "");
}

std::string ErrorOf(const Scene& scene) {
    try {
        Written(scene);
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

// ---- Every record type, from a scene written for the test ---------------------------------

const char* kView =
    "every record type\n"
    "0 2 12\n0 0 0\n0 1 0\n30 25.5\n"
    "Colors\n0.1 0.2 0.3\n0.05 0.05 0.05\n";

const char* kLightsAndSurfaces =
    "Lights\n"
    "1 0 10 10 1 -0.5 0.25 - point, green not attenuated\n"
    "2 5 5 5 1 1 1 -1 -1 -1 25 2 - spot\n"
    "3 -5 5 5 0.5 0.5 0.5 0.5 8 - extended\n"
    "4 0 8 0 0.3 0.3 0.3 1 0 0 0 0 1 4 4 - planar\n"
    "4 0 8 2 0.3 0.3 0.3 0 0 1 0 0 0 3 0 - linear\n"
    "\n"
    "Surfaces\n"
    "1 0.6 0.8 0.196 0.99 0.99 0.99 0 0 0 0 0 0 0 0 0 0 - extra numbers\n"
    "1 -0.9 -0.9 0.9 0.5 0.5 0.5 0.97 0.5 0.5 50 1 0.2 0.99 0 - emitter, noshadow, clamps\n"
    "2 0.5 0.5 0.5 0.3 0.5 0.7 0.1 0.2 0.3 0 0.1 0.2 - Strauss\n"
    "1 0.1 0.2 0.3 0.4 0.5 0.6 0.1 0.1 0.1 1 0.5 0 0 0 - Phong raised to 3\n"
    "\n";

const char* kIdentity = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1";

// One texture of each type: "type object", then the numbers after the matrix.
std::string SectionTextures() {
    const std::pair<const char*, const char*> textures[] = {
        {"0 1", ""},
        {"2 3", "0.4 4"},
        {"3 4", "0.2"},
        {"4 6", "ramp.map"},
        {"5 7", "0 0.6 0.5 2 0.1 6 ramp.map"},
        {"6 8", "0 0.5 0.5 2 4"},
        {"7 10", "-1 - default wood colour"},
        {"7 11", "0.5 0.4 0.3"},
        {"8 13", "0.5"},
        {"9 14", "0.2 -"},
        {"10 15", "2 0.5 0.3"},
        {"11 16", "2 0.5 0.3"},
        {"12 17", "-"},
        {"13 9", "0.3"},
        {"14 12", "ramp.map"},
        {"15 1", "0.2"},
        {"16 2", "-"},
        {"17 3", "0.1 1 2 3 ramp.map"},
        {"18 4", "0 0 1 2 image.ppm"},
        {"19 5", "0.3"},
        {"20 6", "0.2 0.05"},
    };
    std::string text =
        "1 2 2 0 0 0.37 0 2 0 0 0 0 2 0 0 0 0 1 3 - checker, translated\n"
        "4 5 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 - - marble, no matrix, no map\n";
    for (const auto& [head, tail] : textures)
        text += std::string(head) + " " + kIdentity + " " + tail + "\n";
    return text;
}

// Scene objects: 1 sphere, 2 box, 3 cone, 4 polygons, 5-6 triangles, 7 patch, 8 text,
// 9 CSG (10, 11 | 12 CSG (13 | 14)), 15 list (16, 17).
std::string ObjectsText() {
    return std::string(
               "Objects\n"
               "1 1 1 0 0 0 1.5\n"
               "65 0 1 0 0 1 0 2 0 0 0 0 1 0 0 0 0 1\n"
               "65 1 0.5 0 0 0 0 1 0 0.25 0 0 1 0 0 0 0 1 - composes with the first\n"
               "64 3 0 0.5 0 0 0 0 0.5 0 0 0 0 0.5 0 0 0 0 1 0.3 - inline bump\n"
               "2 2 1.5 1 2 3 0.5 0.25 0.125\n"
               "4 3 1 0 0 0 1 0 2 0 0.5\n"
               "5 1 1 1 2 3 0.5 0.5 0.5 - two polygons\n"
               "3 1 2 3\n"
               "4 1 3 4 5\n"
               "\n"
               "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.1 0.1 0.1\n"
               "\n"
               "6 0 1 0 0 0 1 1 1 - per-vertex surfaces, one record wrapped\n"
               "0 0 0 0 0 1 1 0 0 0 0 1 0 1 0 0 0 1 1 2 3\n"
               "0 0 1 0 0 2\n 1 0 1 0 1 0\n 1 1 1 1 1 1 4 4 2\n"
               "\n"
               "6 2 1.2 1 1 1 2 2 2 -\n"
               "0 0 0 0 0 1 1 0 0 0 0 1 0 1 0 0 0 1\n"
               "\n"
               "3 4 1 0 0 0 1 1 1 -\n"
               "1 2 3 4 5 6 7 8 9 10 11 12\n"
               "\n"
               "0 -1 0\n1 -1 0\n-1 0 0\n0 0 0\n1 0 0\n2 0 0\n"
               "-1 1 0\n0 1 0\n1 1 0.5\n2 1 0\n0 2 0\n1 2 0\n"
               "\n"
               "7 1 1 -\n"
               "spacing 0.1\n"
               "orientation 0 0 -1 0 1 0 1 0 0\n"
               "scale 0.4 0.4 0.2\n"
               "encoding enc.ppe\n"
               "font font.ppf\n"
               "at 1.25 1.5 1.6 \" Hello /copyright/ world \"\n"
               "\n"
               "66 0 0 0 1\n"
               "1 1 1 0 0 0 1\n"
               "1 2 1 0.5 0 0 1\n"
               "64 1 0 1 0 0 0.37 0 1 0 0.37 0 0 1 0.37 0 0 0 1 2 - on a CSG member\n"
               "66 1\n"
               "66 0 3 1.5 2\n"
               "2 1 1 0 0 0 1 1 1\n"
               "66 1\n"
               "1 1 1 0 0 0 1.2\n"
               "66 2\n"
               "65 12 1 0 0 0 0 1 0 1 0 0 1 0 0 0 0 1 - on the inner CSG\n"
               "66 2\n"
               "67 0 2 0.5\n"
               "4 1 1 0 0 0 1 0 1 0 1\n"
               "4 1 1 0 1 0 1 0 2 0 0.5\n"
               "67 1\n"
               "\n"
               "Textures\n") +
           SectionTextures();
}

// A folder with the data files the test scene names: the reader only checks that fonts,
// encodings and image maps exist, and reads colour maps.
class SffWriterTest : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() /
               ("sff_writer_test_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_);
        std::ofstream map(dir_ / "ramp.map");
        for (int i = 0; i < 256; ++i) map << i << " " << 255 - i << " " << i / 2 << "\n";
        for (const char* name : {"font.ppf", "enc.ppe", "image.ppm"}) std::ofstream(dir_ / name);
    }
    void TearDown() override { fs::remove_all(dir_); }

    Scene Read(const std::string& objects) {
        return ReadText(std::string(kView) + kLightsAndSurfaces + objects, dir_.string());
    }

    fs::path dir_;
};

TEST_F(SffWriterTest, EveryRecordTypeRoundTrips) {
    const Scene scene = Read(ObjectsText());
    ASSERT_EQ(scene.objects.size(), 17u);
    ASSERT_EQ(scene.textures.size(), 25u);
    ExpectRoundTrip(scene);
}

TEST_F(SffWriterTest, WritesRecordsTheWayTheReferenceReadsThem) {
    const std::string text = Written(Read(ObjectsText()));
    EXPECT_EQ(text.substr(0, text.find('\n')), "SFF written by sfftrace; rtrace needs t1");
    // Inline data, composed transformation and texture records right after their object.
    EXPECT_NE(text.find("\n5 1 1 0 0 0 1 1 1 -\n3 1 2 3\n4 1 3 4 5\n\n1 2 3\n"), std::string::npos)
        << text;
    EXPECT_NE(text.find("\n1 1 1 0 0 0 1.5\n65 1 0.5 0 0 0.5 0 2 0 0.25 0 0 1 0 0 0 0 1\n64 3 1 "),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("\n66 0 3 1.5 2\n65 12 "), std::string::npos) << text;
    EXPECT_NE(text.find("\nAT 1.25 1.5 1.6 \" Hello /copyright/ world \"\n\n64 6 8 "),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("\n67 0 2 0.5\n"), std::string::npos) << text;
    EXPECT_NE(text.find(" " + (dir_ / "ramp.map").string() + "\n"), std::string::npos) << text;
    EXPECT_EQ(text.find("Textures"), std::string::npos) << text;
    EXPECT_EQ(text.substr(text.size() - 7), "\n67 1\n\n") << text;
}

TEST_F(SffWriterTest, NumbersKeepFullPrecision) {
    const Scene scene = Read(
        "Objects\n1 1 1 0.1 0.30000000000000004 -1e-300 0.1234567890123456789\n"
        "2 1 1 100000 -100000 1e-5 1e-12 50000 3.0000000000000004\n");
    const std::string text = Written(scene);
    EXPECT_NE(text.find("\n1 1 1 0.1 0.30000000000000004 -1e-300 0.12345678901234568\n"),
              std::string::npos)
        << text;
    ExpectRoundTrip(scene);
}

TEST_F(SffWriterTest, TransformedMultiPrimitiveBlocksAreSplit) {
    // rtrace aborts on a transformation of a block with several primitives.
    const Scene scene = Read(
        "Objects\n5 1 1 0 0 0 1 1 1 -\n3 1 2 3\n3 4 3 2\n\n0 0 0\n1 0 0\n1 1 0\n2 2 2\n\n"
        "65 0 1 0 0 0.5 0 1 0 0 0 0 1 0 0 0 0 1\n"
        "64 3 1 " +
        std::string(kIdentity) +
        " 0.2\n"
        "6 2 1 0 0 0 1 1 1 -\n0 0 0 0 0 1 1 0 0 0 0 1 0 1 0 0 0 1\n"
        "1 0 0 0 0 1 1 1 0 0 0 1 0 1 0 0 0 1\n\n"
        "65 2 2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1\n");
    const std::string text = Written(scene);
    const Scene back = ReadText(text);
    ASSERT_EQ(back.objects.size(), 4u) << text;
    const auto& block = std::get<PolygonBlock>(scene.objects[0].shape);
    for (int piece = 0; piece < 2; ++piece) {
        const Object& o = back.objects[piece];
        const auto& p = std::get<PolygonBlock>(o.shape);
        ASSERT_EQ(p.polygons.size(), 1u);
        ASSERT_EQ(p.vertices.size(), 3u);
        for (int i = 0; i < 3; ++i)
            EXPECT_EQ(p.vertices[p.polygons[0][i]], block.vertices[block.polygons[piece][i]]);
        EXPECT_EQ(o.transform->m, scene.objects[0].transform->m);
        ASSERT_EQ(o.textures.size(), 1u);
        EXPECT_EQ(back.textures[o.textures[0]].params, std::vector<double>{0.2});
        const auto& t = std::get<TriangleBlock>(back.objects[2 + piece].shape);
        ASSERT_EQ(t.triangles.size(), 1u);
        EXPECT_EQ(t.triangles[0].position,
                  std::get<TriangleBlock>(scene.objects[1].shape).triangles[piece].position);
        EXPECT_EQ(back.objects[2 + piece].transform->m, scene.objects[1].transform->m);
    }
}

TEST_F(SffWriterTest, LargeBlockCoordinatesUseAnExactPowerOfTwoScale) {
    const Scene scene = Read(
        "Objects\n5 1 1 3 0 0 1000 1000 0.001 -\n3 1 2 3\n\n"
        "0.3 0 99.99\n700.1 1 0\n0 1 1\n\n"
        "6 1 1 0 0 0 3000 1 1 -\n0 0 0 0 0 1 99 0 0 0 0 1 0 1 0 0 0 1\n\n");
    const std::string text = Written(scene);
    EXPECT_NE(text.find("\n5 1 1 0 0 0 8 1 1 -\n"), std::string::npos) << text;
    EXPECT_NE(text.find("\n6 1 1 0 0 0 4 1 1 -\n"), std::string::npos) << text;
    ExpectRoundTrip(scene);
}

TEST_F(SffWriterTest, DerivesATypeOneRecordForSurfacesWithoutTheirNumbers) {
    const Scene original = Read("Objects\n1 1 1 0 0 0 1\n");
    Scene scene = original;
    scene.surfaces.erase(scene.surfaces.begin() + 2);  // the Strauss one: per-channel metalness
    for (Surface& s : scene.surfaces) s.written.clear();
    const Scene back = ReadText(Written(scene));
    Scene expected = scene;
    for (size_t i = 0; i < scene.surfaces.size(); ++i)
        expected.surfaces[i].written = back.surfaces[i].written;
    EXPECT_EQ(SceneDiff(expected, back).Report(), "");
    EXPECT_EQ(back.surfaces[1].written, (std::vector<double>{-0.9, -0.9, 0.9, 0.5, 0.5, 0.5, 0.95,
                                                             0.5, 0.5, 50, 1, 0.2, 0.95, 0}));

    Scene strauss = original;
    strauss.surfaces[2].written.clear();
    EXPECT_NE(ErrorOf(strauss).find("cannot write SURFACE 3 as SFF: no type-1 record gives it"),
              std::string::npos)
        << ErrorOf(strauss);
    Scene dark = original;
    dark.surfaces[0].written.clear();
    dark.surfaces[0].emitter = true;
    dark.surfaces[0].color.r = 0.0;  // -0 does not set the emitter flag
    EXPECT_NE(ErrorOf(dark).find("SURFACE 1"), std::string::npos) << ErrorOf(dark);
}

TEST_F(SffWriterTest, ValuesOutsideTheReferenceRangesNameTheObject) {
    Scene scene = Read("Objects\n1 1 1 0 0 0 1\n");
    std::get<SphereShape>(scene.objects[0].shape).radius = 60000;
    EXPECT_EQ(ErrorOf(scene),
              "written.sff:23: cannot write OBJECT 1 (SPHERE) as SFF: Radius 60000 is outside the "
              "reference's range 1e-12..50000");

    // Each record is in range, but their composition is not.
    const Scene composed = Read(
        "Objects\n1 1 1 0 0 0 1\n65 0 1000 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n"
        "65 0 1000 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
    EXPECT_NE(ErrorOf(composed).find("OBJECT 1 (SPHERE) as SFF: TRANSFORM X0 1e+06 is outside"),
              std::string::npos)
        << ErrorOf(composed);

    // Each record is invertible, their composition is not (to the reader's test); found by
    // fuzzing, where the written file failed to read back.
    const Scene singular = Read(
        "Objects\n5 1 1 0 0 0 1 1 1 -\n3 1 2 3\n\n0 0 0\n1 0 0\n0 1 0\n\n"
        "65 0 1e-7 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n65 0 1e-7 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
    EXPECT_NE(ErrorOf(singular).find("OBJECT 1 (POLYGON) as SFF: its transformations compose to "
                                     "a singular matrix"),
              std::string::npos)
        << ErrorOf(singular);

    Scene light = scene;
    light.lights[1].angle = 200;
    EXPECT_NE(ErrorOf(light).find("cannot write LIGHT 2 as SFF: ILLUMINATION Angle 200"),
              std::string::npos)
        << ErrorOf(light);

    Scene cone = Read("Objects\n4 1 1 0 0 0 1 0 1 0 0.5\n");
    std::swap(std::get<ConeShape>(cone.objects[0].shape).baseRadius,
              std::get<ConeShape>(cone.objects[0].shape).apexRadius);
    EXPECT_NE(ErrorOf(cone).find("OBJECT 1 (CONE)"), std::string::npos) << ErrorOf(cone);
}

TEST_F(SffWriterTest, WhatTheReferenceCannotReadIsRefused) {
    // rtrace ends an AT string at its first closing quote.
    const Scene quote = Read("Objects\n7 1 1 -\nfont font.ppf\nat 0 0 0 \"say \"hi\"\"\n\n");
    EXPECT_NE(ErrorOf(quote).find("OBJECT 1 (TEXT) as SFF: its AT string holds a quote"),
              std::string::npos)
        << ErrorOf(quote);

    Scene nested = Read("Objects\n67 0 0 0\n1 1 1 0 0 0 1\n1 1 1 2 0 0 1\n67 1\n");
    Object outer = nested.objects[0];  // a second list around the first one
    outer.shape = ListShape{{0, 1}};
    nested.objects.push_back(outer);
    nested.roots = {3};
    EXPECT_NE(ErrorOf(nested).find("OBJECT 1 (LIST) as SFF: lists cannot be nested"),
              std::string::npos)
        << ErrorOf(nested);

    Scene empty = Read("Objects\n1 1 1 0 0 0 1\n");
    empty.surfaces.clear();
    EXPECT_EQ(ErrorOf(empty), "cannot write the scene as SFF: no surfaces");
}

TEST_F(SffWriterTest, TitleNamesTheCapacityWordsRtraceNeeds) {
    Scene scene = Read("Objects\n1 1 1 0 0 0 1\n");
    scene.surfaces.resize(300, scene.surfaces[0]);
    scene.lights.resize(17, scene.lights[0]);
    const std::string text = Written(scene);
    EXPECT_EQ(text.substr(0, text.find('\n')), "SFF written by sfftrace; rtrace needs +S300 +L17");
}

TEST_F(SffWriterTest, FileIsReplacedWholeOrNotAtAll) {
    const Scene scene = Read("Objects\n1 1 1 0 0 0 1\n");
    const fs::path target = dir_ / "out.sff";
    std::ofstream(target) << "old";
    Warnings warnings;
    WriteSffFile(scene, target.string());
    EXPECT_EQ(SceneDiff(scene, ReadSffFile(target.string(), {}, &warnings)).Report(), "");

    Scene bad = scene;
    std::get<SphereShape>(bad.objects[0].shape).radius = -1;
    EXPECT_THROW(WriteSffFile(bad, target.string()), InputError);
    EXPECT_EQ(SceneDiff(scene, ReadSffFile(target.string(), {}, &warnings)).Report(), "");

    try {
        WriteSffFile(scene, (dir_ / "missing" / "out.sff").string());
        ADD_FAILURE() << "no error";
    } catch (const OutputError& e) {
        EXPECT_EQ(std::string(e.what()), (dir_ / "missing" / "out.sff").string() +
                                             ": cannot write: No such file or directory");
    }
    size_t files = 0;
    for (const auto& entry : fs::directory_iterator(dir_)) files += entry.is_regular_file();
    EXPECT_EQ(files, 5u) << "a temporary file was left behind";
}

// ---- The real scenes ----------------------------------------------------------------------

fs::path SharedDir() {
    if (const char* env = std::getenv("SFFTRACE_SHARED")) return env;
    // tests/unit/sff_writer_test.cpp -> repository root -> ../shared
    return fs::path(__FILE__).parent_path().parent_path().parent_path().parent_path() / "shared";
}

// Reads each scene in `folder` (or the named ones) with its data files beside it, then
// expects the written file to read back to the same scene.
void ExpectScenesRoundTrip(const fs::path& folder, std::vector<std::string> names = {}) {
    if (!fs::is_directory(folder))
        GTEST_SKIP() << folder << " not found (set SFFTRACE_SHARED to the shared folder)";
    if (names.empty())
        for (const auto& entry : fs::directory_iterator(folder))
            if (entry.path().extension() == ".sff") names.push_back(entry.path().filename());
    std::sort(names.begin(), names.end());
    ASSERT_FALSE(names.empty());
    for (const std::string& name : names) {
        SCOPED_TRACE(name);
        Warnings warnings;
        ExpectRoundTrip(ReadSffFile((folder / name).string(), {}, &warnings));
    }
}

TEST(SffWriter, SharedScenesRoundTrip) {
    ExpectScenesRoundTrip(SharedDir() / "scenes", {"demo.sff", "logo.sff", "scn_csgdemo.sff"});
}

TEST(SffWriter, FeatureScenesRoundTrip) {
    ExpectScenesRoundTrip(SharedDir() / "scenes" / "features");
}

TEST(SffWriter, SpdScenesRoundTrip) {
    ExpectScenesRoundTrip(SharedDir() / "spd" / "1");
}

}  // namespace
}  // namespace sfft
