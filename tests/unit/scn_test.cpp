#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <set>
#include <sstream>

#include "scn/scn_preprocess.h"
#include "scn/scn_reader.h"
#include "sff/reader.h"
#include "util/subprocess.h"

namespace sfft {
namespace {

namespace fs = std::filesystem;

// tests/unit/scn_test.cpp -> the repository root.
const fs::path kRepo = fs::path(__FILE__).parent_path().parent_path().parent_path();

fs::path SharedDir() {
    const char* env = std::getenv("SFFTRACE_SHARED");
    return env ? fs::path(env) : kRepo / ".." / "shared";
}

const char* kView = "eye 0 0 10 look 0 0 0 fov 30\n";

Scene Read(const std::string& body, Warnings* w = nullptr) {
    Warnings local;
    return ReadScnText("t.scn", std::string(kView) + body, "", w ? w : &local);
}

std::string ErrorOf(const std::string& text) {
    try {
        Warnings w;
        ReadScnText("t.scn", text, "", &w);
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

// The first difference between two scenes, with a tolerance for scn2sff's %g printing.
class Comparer {
  public:
    std::string Diff(const Scene& a, const Scene& b) {
        Near(a.camera.eye, b.camera.eye, "eye");
        Near(a.camera.look, b.camera.look, "look");
        Near(a.camera.up, b.camera.up, "up");
        Near(a.camera.halfAngleX, b.camera.halfAngleX, "angle x");
        Near(a.camera.halfAngleY, b.camera.halfAngleY, "angle y");
        Near(a.background, b.background, "background");
        Near(a.ambient, b.ambient, "ambient");
        Eq(a.lights.size(), b.lights.size(), "light count");
        for (size_t i = 0; i < std::min(a.lights.size(), b.lights.size()); ++i) {
            const Light &x = a.lights[i], &y = b.lights[i];
            const std::string w = "light " + std::to_string(i);
            Eq(int(x.type), int(y.type), w + " type");
            Near(x.position, y.position, w + " position");
            Near(x.brightness, y.brightness, w + " brightness");
            Eq(x.attenuated == y.attenuated, true, w + " attenuated");
            Near(x.direction, y.direction, w + " direction");
            Near(x.angle, y.angle, w + " angle");
            Near(x.factor, y.factor, w + " factor");
            Near(x.radius, y.radius, w + " radius");
            Eq(x.samples, y.samples, w + " samples");
            Near(x.vector1, y.vector1, w + " vector1");
            Near(x.vector2, y.vector2, w + " vector2");
            Eq(x.samples1, y.samples1, w + " samples1");
            Eq(x.samples2, y.samples2, w + " samples2");
        }
        Eq(a.surfaces.size(), b.surfaces.size(), "surface count");
        for (size_t i = 0; i < std::min(a.surfaces.size(), b.surfaces.size()); ++i) {
            const Surface &x = a.surfaces[i], &y = b.surfaces[i];
            const std::string w = "surface " + std::to_string(i + 1);
            Eq(x.type, y.type, w + " type");
            Eq(x.written.size(), y.written.size(), w + " size");
            for (size_t k = 0; k < std::min(x.written.size(), y.written.size()); ++k)
                Near(x.written[k], y.written[k], w + " number " + std::to_string(k));
        }
        Eq(a.roots == b.roots, true, "roots");
        Eq(a.objects.size(), b.objects.size(), "object count");
        for (size_t i = 0; i < std::min(a.objects.size(), b.objects.size()); ++i)
            Object(a.objects[i], b.objects[i], "object " + std::to_string(i + 1));
        Eq(a.textures.size(), b.textures.size(), "texture count");
        for (size_t i = 0; i < std::min(a.textures.size(), b.textures.size()); ++i) {
            const Texture &x = a.textures[i], &y = b.textures[i];
            const std::string w = "texture " + std::to_string(i + 1);
            Eq(int(x.type), int(y.type), w + " type");
            Eq(x.object, y.object, w + " object");
            Eq(x.surface, y.surface, w + " surface");
            Eq(x.imageFile, y.imageFile, w + " image");
            Eq(x.params.size(), y.params.size(), w + " parameter count");
            for (size_t k = 0; k < std::min(x.params.size(), y.params.size()); ++k)
                Near(x.params[k], y.params[k], w + " parameter");
            Matrix(x.matrix, y.matrix, w + " matrix");
        }
        return first_;
    }

  private:
    void Fail(const std::string& what) {
        if (first_.empty()) first_ = what;
    }
    template <typename T>
    void Eq(const T& x, const T& y, const std::string& what) {
        if (!(x == y)) Fail(what);
    }
    void Near(double x, double y, const std::string& what) {
        if (std::fabs(x - y) > 2e-5 * std::max({1.0, std::fabs(x), std::fabs(y)}))
            Fail(what + ": " + std::to_string(x) + " vs " + std::to_string(y));
    }
    void Near(const Vec3& x, const Vec3& y, const std::string& what) {
        for (int k = 0; k < 3; ++k) Near(x[k], y[k], what);
    }
    template <class OptionalMatrix>  // std::optional or HeapOptional
    void Matrix(const OptionalMatrix& x, const OptionalMatrix& y, const std::string& what) {
        Eq(x.has_value(), y.has_value(), what + " presence");
        if (x && y)
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) Near(x->m[r][c], y->m[r][c], what);
    }
    void Points(const std::vector<Vec3>& x, const std::vector<Vec3>& y, const std::string& w) {
        Eq(x.size(), y.size(), w + " vertex count");
        for (size_t k = 0; k < std::min(x.size(), y.size()); ++k) Near(x[k], y[k], w + " vertex");
    }
    void Object(const sfft::Object& x, const sfft::Object& y, const std::string& w) {
        Eq(int(x.kind), int(y.kind), w + " kind");
        Eq(x.surface, y.surface, w + " surface");
        Near(x.refraction, y.refraction, w + " refraction");
        Eq(x.parent, y.parent, w + " parent");
        Eq(x.textures == y.textures, true, w + " textures");
        Matrix(x.transform, y.transform, w + " transform");
        Eq(x.shape.index(), y.shape.index(), w + " shape");
        if (x.shape.index() != y.shape.index()) return;
        if (auto* s = std::get_if<SphereShape>(&x.shape)) {
            auto& t = std::get<SphereShape>(y.shape);
            Near(s->center, t.center, w + " centre");
            Near(s->radius, t.radius, w + " radius");
        } else if (auto* s = std::get_if<BoxShape>(&x.shape)) {
            auto& t = std::get<BoxShape>(y.shape);
            Near(s->center, t.center, w + " centre");
            Near(s->halfSize, t.halfSize, w + " size");
        } else if (auto* s = std::get_if<ConeShape>(&x.shape)) {
            auto& t = std::get<ConeShape>(y.shape);
            Near(s->base, t.base, w + " base");
            Near(s->apex, t.apex, w + " apex");
            Near(s->baseRadius, t.baseRadius, w + " base radius");
            Near(s->apexRadius, t.apexRadius, w + " apex radius");
        } else if (auto* s = std::get_if<PolygonBlock>(&x.shape)) {
            auto& t = std::get<PolygonBlock>(y.shape);
            Points(s->vertices, t.vertices, w);
            Eq(s->polygons == t.polygons, true, w + " polygons");
        } else if (auto* s = std::get_if<PatchBlock>(&x.shape)) {
            auto& t = std::get<PatchBlock>(y.shape);
            Points(s->vertices, t.vertices, w);
            Eq(s->patches == t.patches, true, w + " patches");
        } else if (auto* s = std::get_if<TriangleBlock>(&x.shape)) {
            auto& t = std::get<TriangleBlock>(y.shape);
            Eq(s->perVertexSurfaces, t.perVertexSurfaces, w + " per-vertex");
            Eq(s->triangles.size(), t.triangles.size(), w + " triangle count");
            for (size_t k = 0; k < std::min(s->triangles.size(), t.triangles.size()); ++k) {
                for (int v = 0; v < 3; ++v) {
                    Near(s->triangles[k].position[v], t.triangles[k].position[v], w + " pos");
                    Near(s->triangles[k].normal[v], t.triangles[k].normal[v], w + " normal");
                }
                Eq(s->triangles[k].surface == t.triangles[k].surface, true, w + " surfaces");
            }
        } else if (auto* s = std::get_if<TextShape>(&x.shape)) {
            Eq(s->commands.size(), std::get<TextShape>(y.shape).commands.size(), w + " text");
        } else if (auto* s = std::get_if<CsgShape>(&x.shape)) {
            auto& t = std::get<CsgShape>(y.shape);
            Eq(int(s->op), int(t.op), w + " op");
            Eq(s->left == t.left && s->right == t.right, true, w + " members");
        } else if (auto* s = std::get_if<ListShape>(&x.shape)) {
            Eq(s->members == std::get<ListShape>(y.shape).members, true, w + " members");
        }
    }

    std::string first_;
};

// ---- lexer, numbers and expressions ----

double SphereRadius(const std::string& radius) {
    const Scene s = Read("sphere 0 0 0 " + radius + "\n");
    return std::get<SphereShape>(s.objects.at(0).shape).radius;
}

TEST(ScnExpr, LiteralsAndOperators) {
    EXPECT_DOUBLE_EQ(SphereRadius(".5"), 0.5);
    EXPECT_DOUBLE_EQ(SphereRadius("2.5e1"), 25.0);
    EXPECT_DOUBLE_EQ(SphereRadius("1d2"), 100.0);
    EXPECT_DOUBLE_EQ(SphereRadius("+2"), 2.0);
    EXPECT_DOUBLE_EQ(SphereRadius("(-2^2)"), 4.0);
    EXPECT_DOUBLE_EQ(SphereRadius("(2^3^2)"), 512.0);
    EXPECT_DOUBLE_EQ(SphereRadius("(2*-3+10)"), 4.0);
    EXPECT_DOUBLE_EQ(SphereRadius("(7|3)"), 1.0);
    EXPECT_DOUBLE_EQ(SphereRadius("(1+2*3)"), 7.0);
    EXPECT_DOUBLE_EQ(SphereRadius("(10-4-3)"), 3.0);
    EXPECT_DOUBLE_EQ(SphereRadius("(8/2/2)"), 2.0);
    EXPECT_DOUBLE_EQ(SphereRadius("(2^-1)"), 0.5);
    EXPECT_DOUBLE_EQ(SphereRadius("-(-3)"), 3.0);
}

TEST(ScnExpr, Functions) {
    EXPECT_NEAR(SphereRadius("rtod(atan(1))"), 45.0, 1e-12);
    EXPECT_NEAR(SphereRadius("(sin(dtor(30))*4)"), 2.0, 1e-12);
    EXPECT_NEAR(SphereRadius("cos(0)"), 1.0, 1e-12);
    EXPECT_NEAR(SphereRadius("(tan(dtor(45)))"), 1.0, 1e-12);
    EXPECT_NEAR(SphereRadius("rtod(asin(1))"), 90.0, 1e-12);
    EXPECT_NEAR(SphereRadius("rtod(acos(0))"), 90.0, 1e-12);
    EXPECT_DOUBLE_EQ(SphereRadius("sqrt(16)"), 4.0);
    EXPECT_DOUBLE_EQ(SphereRadius("(sqrt(0)+1)"), 1.0);
    EXPECT_NEAR(SphereRadius("log(exp(2))"), 2.0, 1e-12);
    EXPECT_DOUBLE_EQ(SphereRadius("abs(-3)"), 3.0);
    EXPECT_DOUBLE_EQ(SphereRadius("max(1, 2*3)"), 6.0);
    EXPECT_DOUBLE_EQ(SphereRadius("min(1, 2)"), 1.0);
    EXPECT_DOUBLE_EQ(SphereRadius("(int(2.9)+int(-2.9)+1)"), 1.0);
    EXPECT_DOUBLE_EQ(SphereRadius("dotvector(1 1 1, 1 2 3)"), 6.0);
}

TEST(ScnExpr, VectorFunctions) {
    const Scene s = Read(
        "sphere addvector(1 2 3, 1 1 1) 1\n"
        "sphere diffvector(1 2 3, 1 1 1) 1\n"
        "sphere scalevector(1 2 3, 2) 1\n"
        "sphere scalevector(1 2 3, 2 0 1) 1\n"
        "disc 0 0 0 normvector(crossvector(1 0 0, 0 0 -1)) 1\n");
    EXPECT_EQ(std::get<SphereShape>(s.objects[0].shape).center, Vec3(2, 3, 4));
    EXPECT_EQ(std::get<SphereShape>(s.objects[1].shape).center, Vec3(0, 1, 2));
    EXPECT_EQ(std::get<SphereShape>(s.objects[2].shape).center, Vec3(2, 4, 6));
    EXPECT_EQ(std::get<SphereShape>(s.objects[3].shape).center, Vec3(2, 0, 3));
    const ConeShape& disc = std::get<ConeShape>(s.objects[4].shape);
    EXPECT_NEAR(disc.apex.y, 0.001, 1e-12);
}

TEST(ScnLexer, CommentsAndNames) {
    const Scene s = ReadScnText("t.scn",
                                "% comment\n; another\n# 12 \"file\"\n"
                                "eye 0 0 10 # trailing\nbackground light_sky_blue\n"
                                "surface matte LightSkyBlue sphere 0 0 0 1\n",
                                "", nullptr);
    EXPECT_NEAR(s.background.x, 0.529412, 1e-9);
    EXPECT_NEAR(s.surfaces.at(0).color.z, 0.980392, 1e-9);
    EXPECT_EQ(s.objects.at(0).loc.line, 6);
    EXPECT_EQ(s.objects.at(0).loc.file(), "t.scn");
}

// ---- statements ----

TEST(ScnView, DefaultsAndAngles) {
    const Scene d = ReadScnText("t.scn", "sphere 0 0 0 1", "", nullptr);
    EXPECT_EQ(d.camera.eye, Vec3(5, 0, 0));
    EXPECT_EQ(d.camera.halfAngleX, 22.5);
    EXPECT_NEAR(d.background.z, 0.7, 1e-12);
    EXPECT_NEAR(d.ambient.x, 0.1, 1e-12);
    const Scene s = ReadScnText(
        "t.scn",
        "from 1 2 3 at 0 0 0 up 0 0 1 angle 20 30 back mono 0.5 ambient red sphere 0 0 0 1", "",
        nullptr);
    EXPECT_EQ(s.camera.eye, Vec3(1, 2, 3));
    EXPECT_EQ(s.camera.up, Vec3(0, 0, 1));
    EXPECT_EQ(s.camera.halfAngleY, 30.0);
    EXPECT_EQ(s.background, Vec3(0.5));
    EXPECT_EQ(s.ambient, Vec3(1, 0, 0));
}

TEST(ScnLight, AllKinds) {
    const Scene s = Read(
        "light point 1 2 3\nlight dir 1 1 1 mono 0.5\nlight spot 0 5 0 0 -1 0 white 30 2\n"
        "light ext 1 1 1 mono 0.5 0.2 4\nlight linear 0 4 0 white 1 0 0 3\n"
        "light planar 0 4 0 white 1 0 0 0 0 1 3 2\nsphere 0 0 0 1\n");
    ASSERT_EQ(s.lights.size(), 6u);
    EXPECT_NEAR(s.lights[1].position.x, -57735.0269, 1e-3);
    EXPECT_FALSE(s.lights[1].attenuated[0]);
    EXPECT_EQ(s.lights[2].type, LightType::Spot);
    EXPECT_EQ(s.lights[2].angle, 30.0);
    EXPECT_EQ(s.lights[3].samples, 4);
    EXPECT_EQ(s.lights[4].samples1, 3);
    EXPECT_EQ(s.lights[4].samples2, 0);
    EXPECT_EQ(s.lights[5].vector2, Vec3(0, 0, 1));
}

TEST(ScnSurface, FormsSharingAndFlags) {
    const Scene s = Read(
        "sphere 0 0 0 1\n"  // default surface
        "surface plastic blue mono 0.3 0.3 sphere 0 0 0 1\n"
        "surface metal yellow mono 0.9 0.9 sphere 0 0 0 1\n"
        "surface plastic blue mono 0.3 0.3 sphere 0 0 0 1\n"
        "surface emitter noshadow matte mono 0.5 sphere 0 0 0 1\n"
        "surface glass white mono 0.9 surface matte red sphere 0 0 0 1\n");
    ASSERT_EQ(s.surfaces.size(), 6u);
    EXPECT_EQ(s.objects[3].surface, 1);  // shared with the first plastic
    EXPECT_NEAR(s.surfaces[1].written[3], 0.97, 1e-12);
    EXPECT_NEAR(s.surfaces[1].written[9], 37, 1e-12);
    EXPECT_NEAR(s.surfaces[2].written[10], 1, 1e-12);
    EXPECT_TRUE(s.surfaces[3].emitter);
    EXPECT_TRUE(s.surfaces[3].noshadow);
    EXPECT_NEAR(s.objects[5].refraction, 1.52, 1e-12);
}

TEST(ScnObject, ClosedCylinderGetsCaps) {
    const Scene s = Read("cylinder 0 0 0 0 1 0 0.5\ncone open 0 1 0 0 0 0 0.5\n");
    ASSERT_EQ(s.objects.size(), 4u);
    const ConeShape& cap = std::get<ConeShape>(s.objects[1].shape);
    EXPECT_NEAR(cap.apex.y, 1.001, 1e-12);
    EXPECT_NEAR(std::get<ConeShape>(s.objects[3].shape).apexRadius, 5e-7, 1e-15);
}

TEST(ScnObject, PolygonsAndSolids) {
    const Scene s = Read(
        "polygon 4 0 0 0 1 0 0 1 1 0 0 1 0\ntriangle 0 0 0 1 0 0 0 1 0\n"
        "wedge 0 0 0 1 0 0 0 1 0 1\ntetra 0 0 0 1 0 0 0 1 0 0 0 1\n"
        "prism 1 3 1 0 0 0 0 0 0 1 0\npyramid 1 3 1 0 0 0 0 0 0 1 0\n");
    EXPECT_EQ(std::get<PolygonBlock>(s.objects[0].shape).vertices.size(), 4u);
    EXPECT_EQ(std::get<PolygonBlock>(s.objects[2].shape).polygons.size(), 5u);
    EXPECT_EQ(s.objects.size(), 2u + 1 + 1 + 5 + 4);
}

TEST(ScnObject, Torus) {
    const Scene s = Read("torus 2 0.5\ntorus 2 0.5 0 90 5 5\n");
    EXPECT_EQ(s.objects.size(), 2u * 16 * 8 + 2 * 5 * 5 + 2);
}

TEST(ScnCsg, TreeListAndWrapping) {
    const Scene s = Read(
        "csg subtraction begin sphere 0 0 0 1 csg next cylinder 0 -2 0 0 2 0 0.5 csg end\n"
        "list begin sphere 0 0 0 1 sphere 1 0 0 1 list end\n");
    ASSERT_EQ(s.objects[0].kind, ObjectKind::Csg);
    const CsgShape& csg = std::get<CsgShape>(s.objects[0].shape);
    EXPECT_EQ(csg.op, CsgOp::Difference);
    ASSERT_EQ(csg.right.size(), 1u);
    EXPECT_EQ(s.objects[csg.right[0]].kind, ObjectKind::List);
    EXPECT_EQ(s.roots.size(), 2u);
}

TEST(ScnTransform, OrderAndScopes) {
    const Scene s = Read(
        "transform scale 2\ngroup transform translate 1 0 0 sphere 0 0 0 1 ungroup\n"
        "sphere 0 0 0 1\ntransform none sphere 0 0 0 1\n");
    ASSERT_TRUE(s.objects[0].transform);
    // Inner (translate) first, then the outer scale.
    EXPECT_EQ(s.objects[0].transform->TransformPoint(Vec3(0)), Vec3(2, 0, 0));
    EXPECT_EQ(s.objects[1].transform->TransformPoint(Vec3(1, 0, 0)), Vec3(2, 0, 0));
    EXPECT_FALSE(s.objects[2].transform);
}

TEST(ScnTexture, RecordsAndLocal) {
    const Scene s = Read(
        "surface matte white\ntexture checker surface matte black scale 0.5\n"
        "transform translate 1 0 0\ntexture local\ntexture wood\nsphere 0 0 0 1\n");
    ASSERT_EQ(s.textures.size(), 3u);
    EXPECT_EQ(s.textures[0].type, TextureType::Checker);
    EXPECT_EQ(s.textures[0].surface, 1);
    EXPECT_EQ(s.textures[1].type, TextureType::Null);
    EXPECT_EQ(s.textures[2].type, TextureType::Wood);
}

// Each texture word of SCN is the SFF texture type of that name (but fbmbump, whose record
// scn2sff writes one number short, and imagemap, which needs an image file).
TEST(ScnTexture, EachKindIsItsSffType) {
    const std::pair<const char*, TextureType> kinds[] = {
        {"checker surface matte black", TextureType::Checker},
        {"blotch 0.5 surface matte black", TextureType::Blotch},
        {"bump 0.5", TextureType::Bump},
        {"marble", TextureType::Marble},
        {"fbm 0.5 1 0.5 2 0.5 4", TextureType::Fbm},
        {"wood 0.5 0.4 0.3", TextureType::Wood},
        {"round 0.5", TextureType::Round},
        {"bozo 0.5", TextureType::Bozo},
        {"ripples 1 2 0.5", TextureType::Ripples},
        {"waves 1 2 3", TextureType::Waves},
        {"spotted", TextureType::Spotted},
        {"dents 0.5", TextureType::Dents},
        {"agate", TextureType::Agate},
        {"wrinkles 0.5", TextureType::Wrinkles},
        {"granite", TextureType::Granite},
        {"gradient 0.5 1 0 0", TextureType::Gradient},
        {"gloss 0.5", TextureType::Gloss},
        {"bump3 0.5", TextureType::Bump3},
    };
    for (const auto& [words, type] : kinds) {
        const Scene s = Read(std::string("texture ") + words + "\nsphere 0 0 0 1\n");
        ASSERT_EQ(s.textures.size(), 1u) << words;
        EXPECT_EQ(s.textures[0].type, type) << words;
    }
}

// A warning about a data file keeps the data file's location; only those about the SFF text
// move to the SCN line they came from.
TEST(ScnTexture, DataFileWarningsKeepTheirLocation) {
    const fs::path map =
        fs::temp_directory_path() / ("sfftrace_scn_" + std::to_string(getpid()) + ".map");
    std::ofstream out(map);
    for (int i = 0; i < 255; ++i) out << i << ' ' << i << ' ' << i << '\n';
    out << "1.2.3 4 5\n";
    out.close();
    Warnings w;
    Read("texture marble " + map.string() + "\nsphere 0 0 0 1\n", &w);
    fs::remove(map);
    ASSERT_EQ(w.Entries().size(), 1u);
    EXPECT_EQ(w.Entries()[0].loc.file(), map.string());
    EXPECT_EQ(w.Entries()[0].loc.line, 256);
    EXPECT_EQ(w.All()[0], map.string() +
                              ":256: warning: '1.2.3' is read as 1.2 and then what follows it, "
                              "as rtrace reads it (a typing mistake?)");
}

// ---- the shared test scenes against scn2sff's output ----

TEST(ScnScenes, MatchScn2sffOutput) {
    const fs::path dir = SharedDir() / "scenes" / "scn";
    if (!fs::exists(dir)) GTEST_SKIP() << "no shared scenes at " << dir;
    // Those that need the C preprocessor are read only where it is installed.
    std::set<std::string> preprocessed;
    if (!ProgramExists("cpp")) preprocessed.insert("scn_expr");
    int compared = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        if (entry.path().extension() != ".scn") continue;
        const std::string stem = entry.path().stem().string();
        if (preprocessed.count(stem)) continue;
        SCOPED_TRACE(stem);
        Warnings w1, w2;
        const Scene sff = ReadSffFile(fs::path(entry.path()).replace_extension(".sff").string(),
                                      ReaderOptions{}, &w1);
        try {
            const Scene scn = ReadScnFile(entry.path().string(), &w2);
            EXPECT_EQ(Comparer().Diff(scn, sff), "");
            EXPECT_EQ(w2.All().size(), w1.All().size());
        } catch (const InputError& e) {
            ADD_FAILURE() << e.what();
        }
        ++compared;
    }
    EXPECT_GT(compared, 10);
}

// scn_expr needs cpp; its macros are expanded here the way cpp would (so the expressions are
// checked where cpp is not installed).
TEST(ScnScenes, ExpressionsMatchScn2sffOutput) {
    const fs::path dir = SharedDir() / "scenes" / "scn";
    if (!fs::exists(dir)) GTEST_SKIP() << "no shared scenes at " << dir;
    std::ifstream in(dir / "scn_expr.scn");
    std::string text, line;
    while (std::getline(in, line)) {
        if (line.find("/*") != std::string::npos || line.find("*/") != std::string::npos) {
            text += "\n";
            continue;
        }
        line = std::regex_replace(line, std::regex(R"(RING\((\w+)\))"),
                                  "sphere (2*cos(dtor($1))) (R+0.1) (2*sin(dtor($1))) R");
        text += std::regex_replace(line, std::regex(R"(\bR\b)"), "0.5") + "\n";
    }
    Warnings w;
    ScnOptions none;  // the #define lines are comments here
    none.preprocessor = ScnOptions::Preprocessor::None;
    const Scene scn = ReadScnText("scn_expr.scn", text, dir.string(), &w, none);
    const Scene sff = ReadSffFile((dir / "scn_expr.sff").string(), ReaderOptions{}, &w);
    EXPECT_EQ(Comparer().Diff(scn, sff), "");
    // The comparison notices a difference.
    const Scene other = ReadSffFile((dir / "scn_lights.sff").string(), ReaderOptions{}, &w);
    EXPECT_NE(Comparer().Diff(scn, other), "");
}

// ---- the preprocessor (scn2sff's C M P) ----

#define SKIP_WITHOUT_CPP() \
    if (!ProgramExists("cpp")) GTEST_SKIP() << "cpp is not installed"

// A folder of its own under the system's temporary folder, holding the given files.
fs::path Folder(const std::string& name,
                const std::vector<std::pair<std::string, std::string>>& files) {
    const fs::path dir =
        fs::temp_directory_path() / ("sfftrace-scn-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    for (const auto& f : files) {
        fs::create_directories((dir / f.first).parent_path());
        std::ofstream(dir / f.first) << f.second;
    }
    return dir;
}

std::string ErrorOfFile(const fs::path& path, const ScnOptions& options = {}) {
    try {
        Warnings w;
        ReadScnFile(path.string(), &w, options);
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

TEST(ScnPreprocessor, DirectivesFoundOnlyAtLineStarts) {
    std::string d;
    EXPECT_EQ(FirstDirectiveLine("sphere 0 0 0 1\n  #define R 1\n", &d), 2);
    EXPECT_EQ(d, "#define");
    EXPECT_EQ(FirstDirectiveLine("% x\n\n#include \"a.scn\"\n", &d), 3);
    EXPECT_EQ(d, "#include");
    EXPECT_EQ(FirstDirectiveLine("#if 0\n#endif\n", &d), 1);
    EXPECT_EQ(d, "#if");
    EXPECT_EQ(FirstDirectiveLine("#ifdef X\n", &d), 1);
    EXPECT_EQ(d, "#ifdef");
    // Comments, as scn2sff reads them without C.
    EXPECT_EQ(FirstDirectiveLine("# define R 1\n# eye 0 0 1\n#defined\nsphere #define\n", &d), 0);
    EXPECT_EQ(FirstDirectiveLine("#iffy\n#included\n# 12 \"file\"\n", &d), 0);
}

TEST(ScnPreprocessor, LineMarkersMapLinesBack) {
    const ScnSourceMap m = ScnSourceMap::FromMarkers(
        "# 0 \"main.scn\"\n"          // 1
        "# 1 \"main.scn\"\n"          // 2
        "sphere\n"                    // 3: main.scn 1
        "# 1 \"sub/a\\\"b.scn\" 1\n"  // 4
        "cone\n"                      // 5: sub/a"b.scn 1
        "#line 10 \"m4.scn\"\n"       // 6
        "box\n"                       // 7: m4.scn 10
        "#line 20\n"                  // 8
        "disc\n"                      // 9: m4.scn 20
        "# 3 \"main.scn\" 2\n"        // 10
        "ring\n",                     // 11: main.scn 3
        "scene.scn", "main.scn");
    auto at = [&](int line) { return m.At(line).ToString(); };
    EXPECT_EQ(at(3), "scene.scn:1");
    EXPECT_EQ(at(5), "sub/a\"b.scn:1");
    EXPECT_EQ(at(7), "m4.scn:10");
    EXPECT_EQ(at(9), "m4.scn:20");
    EXPECT_EQ(at(11), "scene.scn:3");
    EXPECT_EQ(at(12), "scene.scn:4");  // the end of the input, after the last newline
    EXPECT_EQ(ScnSourceMap("t.scn").At(7).ToString(), "t.scn:7");
}

TEST(ScnPreprocessor, DefinedConstantsAndMacros) {
    SKIP_WITHOUT_CPP();
    // Automatic: the text has #define lines.
    const Scene s = ReadScnText("t.scn",
                                "#define R 0.5\n#define BALL(x) sphere x 0 0 (R*2)\n"
                                "/* a C comment */\n" +
                                    std::string(kView) + "BALL(1) BALL(-1)\nsphere 0 0 0 R\n",
                                "", nullptr);
    ASSERT_EQ(s.objects.size(), 3u);
    EXPECT_DOUBLE_EQ(std::get<SphereShape>(s.objects[0].shape).radius, 1.0);
    EXPECT_EQ(std::get<SphereShape>(s.objects[1].shape).center, Vec3(-1, 0, 0));
    EXPECT_DOUBLE_EQ(std::get<SphereShape>(s.objects[2].shape).radius, 0.5);
    EXPECT_EQ(s.objects[2].loc.ToString(), "t.scn:6");
    // The same with the option, and an error after the macros names its own line.
    ScnOptions cpp;
    cpp.preprocessor = ScnOptions::Preprocessor::Cpp;
    try {
        ReadScnText("t.scn", "#define R 0\n\n" + std::string(kView) + "sphere 0 0 0 R\n", "",
                    nullptr, cpp);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.Loc().ToString(), "t.scn:4") << e.what();
    }
    // Off: # lines are comments, and R an unknown name.
    ScnOptions none;
    none.preprocessor = ScnOptions::Preprocessor::None;
    try {
        ReadScnText("t.scn", "#define R 1\nsphere 0 0 0 R\n", "", nullptr, none);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), "t.scn:2: col 14: parse error at \"R\"");
    }
}

TEST(ScnPreprocessor, ErrorInAnIncludedFileNamesIt) {
    SKIP_WITHOUT_CPP();
    const fs::path dir = Folder(
        "include",
        {{"main.scn", "#include \"parts/floor.scn\"\n" + std::string(kView) + "sphere 0 0 0 1\n"},
         {"parts/floor.scn",
          "surface matte red\n\n"
          "box 0 0 0 1 1 @\n"},
         {"after.scn", "#include \"parts/ok.scn\"\n\n\nsphere 0 0 0 (1/0)\n"},
         {"parts/ok.scn", std::string(kView) + "\n\n\n\n\n\n\n\n\n\n"
                                               "sphere 0 0 0 1\n"}});
    EXPECT_EQ(ErrorOfFile(dir / "main.scn"),
              (dir / "parts/floor.scn").string() + ":3: col 15: parse error at \"@\"");
    // Lines of the including file after the include keep their numbers.
    EXPECT_EQ(ErrorOfFile(dir / "after.scn"),
              (dir / "after.scn").string() + ":4: col 16: division by ZERO");
}

TEST(ScnPreprocessor, MissingProgramAndFailures) {
    const fs::path dir =
        Folder("missing", {{"m.scn", "#define R 1\n" + std::string(kView) + "sphere 0 0 0 R\n"},
                           {"plain.scn", std::string(kView) + "sphere 0 0 0 1\n"},
                           {"noinc.scn", "#include \"nowhere.scn\"\n"}});
    ScnOptions missing{ScnOptions::Preprocessor::Cpp, {"/nonexistent/sfftrace-test-cpp"}};
    EXPECT_EQ(ErrorOfFile(dir / "plain.scn", missing),
              (dir / "plain.scn").string() +
                  ": cannot run the preprocessor \"/nonexistent/sfftrace-test-cpp\": No such file "
                  "or directory (install one, e.g. Debian's cpp package, or name it with "
                  "--cpp=PROGRAM)");
    // Automatic: the error names the directive that asked for it.
    ScnOptions automatic{ScnOptions::Preprocessor::Auto, {"sfftrace-test-no-such-cpp"}};
    const std::string e = ErrorOfFile(dir / "m.scn", automatic);
    EXPECT_EQ(e.rfind((dir / "m.scn").string() +
                          ":1: #define needs the C preprocessor, but \"sfftrace-test-no-such-cpp\" "
                          "could not be run: No such file or directory.",
                      0),
              0u)
        << e;
    EXPECT_NE(e.find("--no-scn-cpp"), std::string::npos);
    // A file without directives needs no preprocessor in automatic mode.
    EXPECT_EQ(ErrorOfFile(dir / "plain.scn", automatic), "no error");
    // A program that fails: its exit status and messages.
    ScnOptions failing{ScnOptions::Preprocessor::Cpp, {"false"}};
    if (ProgramExists("false")) {
        EXPECT_EQ(
            ErrorOfFile(dir / "plain.scn", failing),
            (dir / "plain.scn").string() + ": the preprocessor \"false\" failed (exit status 1)");
    }
    if (ProgramExists("cpp")) {
        const std::string f = ErrorOfFile(dir / "noinc.scn");
        EXPECT_NE(f.find("the C preprocessor \"cpp\" failed (exit status 1):\n"), std::string::npos)
            << f;
        EXPECT_NE(f.find("nowhere.scn"), std::string::npos) << f;
    }
}

TEST(ScnPreprocessor, StandardInputThroughAProgram) {
    // Any program may stand in for cpp: cat passes the text through unchanged.
    if (!ProgramExists("cat")) GTEST_SKIP() << "no cat";
    ScnOptions cat{ScnOptions::Preprocessor::Cpp, {"cat"}};
    const Scene s =
        ReadScnText("in.scn", std::string(kView) + "\nsphere 0 0 0 2\n", "", nullptr, cat);
    EXPECT_DOUBLE_EQ(std::get<SphereShape>(s.objects.at(0).shape).radius, 2.0);
    EXPECT_EQ(s.objects[0].loc.ToString(), "in.scn:3");
    // A large scene: the text goes in while the output comes out.
    std::string big(kView);
    for (int i = 0; i < 20000; ++i) big += "sphere " + std::to_string(i) + " 0 0 0.25\n";
    EXPECT_EQ(ReadScnText("big.scn", big, "", nullptr, cat).objects.size(), 20000u);
}

// ---- malformed files ----

struct BadCase {
    const char* file;
    int line;
    const char* message;
};

TEST(ScnErrors, MalformedFiles) {
    const fs::path dir = kRepo / "tests" / "scn";
    std::ifstream list(dir / "errors.tsv");
    ASSERT_TRUE(list) << "missing tests/scn/errors.tsv";
    std::string row;
    int cases = 0;
    while (std::getline(list, row)) {
        if (row.empty() || row[0] == '#') continue;
        std::istringstream in(row);
        std::string file, line, message, needs;
        std::getline(in, file, '\t');
        std::getline(in, line, '\t');
        std::getline(in, message, '\t');
        std::getline(in, needs);
        SCOPED_TRACE(file);
        if (!needs.empty() && !ProgramExists(needs)) {
            std::cout << file << ": left out, " << needs << " is not installed\n";
            continue;
        }
        try {
            Warnings w;
            ReadScnFile((dir / file).string(), &w);
            ADD_FAILURE() << "no error";
        } catch (const InputError& e) {
            EXPECT_EQ(e.Loc().line, std::stoi(line)) << e.what();
            EXPECT_NE(e.Message().find(message), std::string::npos) << e.what();
        }
        ++cases;
    }
    EXPECT_GE(cases, 20);
}

TEST(ScnErrors, ColumnAndUnsupported) {
    EXPECT_EQ(ErrorOf("sphere 0 0 0 1\n  box 0 0 0 @"), "t.scn:2: col 13: parse error at \"@\"");
    EXPECT_EQ(ErrorOf("group triangle normal file a.tri ungroup"),
              "t.scn:1: col 7: not supported yet: triangle normal file without a translation "
              "inside a scope");
    EXPECT_EQ(ErrorOf("sphere 0 0 0 (1/0)"), "t.scn:1: col 16: division by ZERO");
}

}  // namespace
}  // namespace sfft
