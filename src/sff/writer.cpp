#include "sff/writer.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <type_traits>

#include "scene/sff_schema.h"
#include "sff/lexer.h"
#include "sff/reader.h"
#include "util/staged_files.h"

namespace sfft {

namespace {

// Textures go out as records 64 right after their object (rtrace t1), not as a Textures
// section (t2): rtrace resolves a section's object numbers through a table filled while the
// objects are read, which goes stale when it joins a CSG subtree's members under inserted
// union nodes or moves a list's members into the list, so a section texture on such a member
// lands on another object. A record 64 is applied before anything moves. sfftrace reads
// records 64 by default, so the file renders the same in both; under t2 rtrace would only skip
// them. Transformations are placed right after their object for the same reason.
//
// rtrace's default capacities are 256 surfaces, 16 lights and 25000 objects (primitives,
// glyphs and CSG nodes, counted as it creates them); larger scenes need its +S, +L and +O
// words. The title line names the t1, +S and +L words a file needs; the object count depends
// on the fonts, so +O is left to the user.

using sff::kCoordMax;
using sff::kRefractionMax;
using sff::kRoundoff;
using sff::kScaleMax;
using sff::kSizeMax;
constexpr size_t kNameMax = 254;     // rtrace reads file names into char[255]
constexpr size_t kTextNameMax = 98;  // and text3d font and encoding names into char[100]
constexpr double kSurfaceTolerance = 1e-9;
const char* const kAxes[] = {"X", "Y", "Z"};
const char* const kChannels[] = {"Red", "Green", "Blue"};

// Block vertices are written with origin 0 and scale 1, so that rtrace's value * scale +
// origin gives back exactly the coordinates sfftrace holds. An axis whose coordinates exceed
// the reference's range is scaled by a power of two instead, which is just as exact.
Vec3 ExactScale(const std::vector<Vec3>& points) {
    Vec3 scale(1.0);
    for (int axis = 0; axis < 3; ++axis) {
        double largest = 0.0;
        for (const Vec3& p : points) largest = std::max(largest, std::fabs(p[axis]));
        while (scale[axis] < kScaleMax && largest / scale[axis] > kCoordMax) scale[axis] *= 2.0;
    }
    return scale;
}

bool Near(const Rgb& a, const Rgb& b) {
    for (int c = 0; c < 3; ++c)
        if (std::fabs(a[c] - b[c]) > kSurfaceTolerance * std::max(1.0, std::fabs(a[c])))
            return false;
    return true;
}

// The reader defines what a surface record means, so a record derived for a surface without
// `written` is read back by it and must give the surface it stands for.
bool SameDerivedFields(const Surface& a, const Surface& b) {
    return a.emitter == b.emitter && a.noshadow == b.noshadow && Near(a.color, b.color) &&
           Near(a.diffuse, b.diffuse) && Near(a.specular, b.specular) &&
           Near(a.transparent, b.transparent) && Near(a.metalness, b.metalness) &&
           Near(a.diffuseFactor, b.diffuseFactor) && Near(Rgb(a.phong), Rgb(b.phong));
}

Surface ReadBackSurface(const std::string& record) {
    const std::string text =
        "derived surface\n0 0 1\n0 0 0\n0 1 0\n30 30\nColors\n0 0 0\n0 0 0\nLights\n\n"
        "Surfaces\n" +
        record + "\n\nObjects\n1 1 1 0 0 0 1\n";
    Warnings ignored;
    return ReadSffText("derived surface", text, "", ReaderOptions{}, &ignored).surfaces.at(0);
}

class SffWriter {
  public:
    SffWriter(const Scene& scene, std::ostream& out) : scene_(scene), out_(out) {}

    void Write();

  private:
    std::string Title() const;
    void WriteView();
    void WriteLight(int index);
    void WriteSurface(int index);
    std::vector<double> DerivedType1(const Surface& s);
    void WriteObject(int index);
    void WriteGroup(const Object& object);
    void WriteBlocks(const Object& object);
    template <typename IndexList>
    void WriteIndexedBlock(const Object& object, const std::vector<Vec3>& pool,
                           std::vector<IndexList> lists, bool compact);
    void WriteTriangles(const Object& object, const TriangleBlock& block);
    void WriteText(const Object& object, const TextShape& text);
    void BeginPrimitive(const Object& object, bool perVertexSurfaces = false);
    void FinishObject(const Object& object);
    void WriteTexture(int index, int objectNumber);
    void WriteMatrix(const Mat4& m);

    // Building a record: every number is checked against the reference's range as it is added.
    void About(const FileLoc& loc, std::string what) {
        loc_ = loc;
        what_ = std::move(what);
    }
    void Word(const std::string& word) {
        if (!line_.empty()) line_ += ' ';
        line_ += word;
    }
    void Int(long value) { Word(std::to_string(value)); }
    void Num(double value, double lo, double hi, const std::string& field);
    void Vec(const Vec3& v, double lo, double hi, const std::string& field,
             const char* const* parts = kAxes);
    void SurfaceRef(int surface, bool zeroAllowed, const std::string& field);
    void FileName(const std::string& path, size_t limit, const std::string& field);
    void EndLine() {
        out_ << line_ << '\n';
        line_.clear();
    }
    void EmptyLine() { out_ << '\n'; }
    [[noreturn]] void Fail(const std::string& message) const {
        throw InputError(loc_, "cannot write " + what_ + " as SFF: " + message);
    }

    const Scene& scene_;
    std::ostream& out_;
    std::string line_;
    FileLoc loc_;
    std::string what_;  // what errors name, e.g. "OBJECT 3 (SPHERE)"
    int written_ = 0;   // scene objects written: the number of the latest one
    bool insideList_ = false;
};

void SffWriter::Num(double value, double lo, double hi, const std::string& field) {
    if (!(value >= lo && value <= hi))
        Fail(field + " " + FormatNumber(value) + " is outside the reference's range " +
             FormatNumber(lo) + ".." + FormatNumber(hi));
    Word(FormatNumber(value));
}

void SffWriter::Vec(const Vec3& v, double lo, double hi, const std::string& field,
                    const char* const* parts) {
    for (int c = 0; c < 3; ++c) Num(v[c], lo, hi, field + " " + parts[c]);
}

void SffWriter::SurfaceRef(int surface, bool zeroAllowed, const std::string& field) {
    Num(surface + 1, zeroAllowed ? 0.0 : 1.0, static_cast<double>(scene_.surfaces.size()), field);
}

void SffWriter::FileName(const std::string& path, size_t limit, const std::string& field) {
    std::error_code ec;
    const std::string name = std::filesystem::absolute(path, ec).lexically_normal().string();
    if (ec) Fail(field + " '" + path + "': " + ec.message());
    if (name.size() > limit)
        Fail(field + " '" + name + "' is longer than rtrace's limit of " + std::to_string(limit) +
             " characters");
    if (std::any_of(name.begin(), name.end(), [](unsigned char c) { return std::isspace(c); }))
        Fail(field + " '" + name + "' contains white space, which ends a file name in SFF");
    Word(name);
}

std::string SffWriter::Title() const {
    std::string needs;
    if (!scene_.textures.empty()) needs += " t1";
    if (scene_.surfaces.size() > 256) needs += " +S" + std::to_string(scene_.surfaces.size());
    if (scene_.lights.size() > 16) needs += " +L" + std::to_string(scene_.lights.size());
    return "SFF written by sfftrace" + (needs.empty() ? "" : "; rtrace needs" + needs);
}

void SffWriter::Write() {
    if (scene_.surfaces.empty()) throw InputError("cannot write the scene as SFF: no surfaces");
    if (scene_.roots.empty()) throw InputError("cannot write the scene as SFF: no objects");
    out_ << Title() << '\n';
    WriteView();
    out_ << "Lights\n";
    for (size_t i = 0; i < scene_.lights.size(); ++i) WriteLight(static_cast<int>(i));
    EmptyLine();
    out_ << "Surfaces\n";
    for (size_t i = 0; i < scene_.surfaces.size(); ++i) WriteSurface(static_cast<int>(i));
    EmptyLine();
    out_ << "Objects\n";
    for (int root : scene_.roots) WriteObject(root);
    EmptyLine();
}

void SffWriter::WriteView() {
    const Camera& cam = scene_.camera;
    About(cam.loc, "the VIEW");
    const char* fields[] = {"EYE POINT", "LOOK POINT", "UP VECTOR"};
    const Vec3* points[] = {&cam.eye, &cam.look, &cam.up};
    for (int i = 0; i < 3; ++i) {
        Vec(*points[i], -kCoordMax, kCoordMax, fields[i]);
        EndLine();
    }
    Num(cam.halfAngleX, sff::kViewAngleMin, sff::kViewAngleMax, "HORIZONTAL VIEW Angle");
    Num(cam.halfAngleY, sff::kViewAngleMin, sff::kViewAngleMax, "VERTICAL VIEW Angle");
    EndLine();
    out_ << "Colors\n";
    About(FileLoc{}, "the COLORS");
    Vec(scene_.background, 0.0, 1.0, "BACK COLOR", kChannels);
    EndLine();
    Vec(scene_.ambient, 0.0, 1.0, "LIGHT AMBIENT", kChannels);
    EndLine();
}

void SffWriter::WriteLight(int index) {
    const Light& light = scene_.lights[index];
    About(light.loc, "LIGHT " + std::to_string(index + 1));
    Int(static_cast<int>(light.type));
    Vec(light.position, -kCoordMax, kCoordMax, "POSITION");
    for (int c = 0; c < 3; ++c)  // a negative channel is not attenuated
        Num(light.attenuated[c] ? light.brightness[c] : -light.brightness[c], -sff::kBrightnessMax,
            sff::kBrightnessMax, std::string("BRIGHTNESS ") + kChannels[c]);
    switch (light.type) {
        case LightType::Point:
            break;
        case LightType::Spot:
            Vec(light.direction, -kCoordMax, kCoordMax, "VECTOR");
            Num(light.angle, 0.0, sff::kSpotAngleMax, "ILLUMINATION Angle");
            Num(light.factor, 1.0, sff::kSpotFactorMax, "LIGHTING Factor");
            break;
        case LightType::Extended:
            Num(light.radius, 0.0, kCoordMax, "Radius");
            Num(light.samples, 1.0, sff::kLightSamplesMax, "Samples");
            break;
        case LightType::Planar:
            Vec(light.vector1, -kCoordMax, kCoordMax, "VECTOR1");
            Vec(light.vector2, -kCoordMax, kCoordMax, "VECTOR2");
            Num(light.samples1, 1.0, sff::kLightSamplesMax, "VECTOR1 Samples");
            Num(light.samples2, 0.0, sff::kLightSamplesMax, "VECTOR2 Samples");
            break;
    }
    EndLine();
}

std::vector<double> SffWriter::DerivedType1(const Surface& s) {
    std::vector<double> numbers = {s.emitter ? -s.color.r : s.color.r,
                                   s.noshadow ? -s.color.g : s.color.g, s.color.b};
    for (const Rgb* rgb : {&s.diffuse, &s.specular})
        numbers.insert(numbers.end(), {rgb->r, rgb->g, rgb->b});
    numbers.insert(numbers.end(),
                   {s.phong, s.metalness.r, s.transparent.r, s.transparent.g, s.transparent.b});
    std::string record = "1";
    for (double v : numbers) record += " " + FormatNumber(v);
    try {
        if (SameDerivedFields(ReadBackSurface(record), s)) return numbers;
    } catch (const InputError& e) {
        Fail("its type-1 form (" + record + ") is not valid: " + e.Message());
    }
    Fail("no type-1 record gives it (per-channel metalness, or its derived fields disagree)");
}

void SffWriter::WriteSurface(int index) {
    const Surface& s = scene_.surfaces[index];
    About(s.loc, "SURFACE " + std::to_string(index + 1));
    const int type = s.written.empty() ? 1 : s.type;
    if (type != 1 && type != 2) Fail("invalid SURFACE ID " + std::to_string(type));
    const std::vector<double> numbers = s.written.empty() ? DerivedType1(s) : s.written;
    const std::vector<sff::Field>& fields = sff::SurfaceRecordOf(type).numbers;
    if (numbers.size() != fields.size())
        Fail("a type-" + std::to_string(type) + " record has " + std::to_string(fields.size()) +
             " numbers after its type, not " + std::to_string(numbers.size()));
    Int(type);
    for (size_t i = 0; i < fields.size(); ++i)
        Num(numbers[i], fields[i].lo, fields[i].hi, "number " + std::to_string(i + 1));
    EndLine();
}

void SffWriter::WriteObject(int index) {
    const Object& object = scene_.objects.at(index);
    About(object.loc,
          "OBJECT " + std::to_string(index + 1) + " (" + ObjectKindName(object.kind) + ")");
    switch (object.kind) {
        case ObjectKind::Sphere: {
            const auto& s = std::get<SphereShape>(object.shape);
            BeginPrimitive(object);
            Vec(s.center, -kCoordMax, kCoordMax, "CENTER");
            Num(s.radius, kRoundoff, kSizeMax, "Radius");
            break;
        }
        case ObjectKind::Box: {
            const auto& b = std::get<BoxShape>(object.shape);
            BeginPrimitive(object);
            Vec(b.center, -kCoordMax, kCoordMax, "CENTER");
            Vec(b.halfSize, kRoundoff, kSizeMax, "SIZE");
            break;
        }
        case ObjectKind::Cone: {
            const auto& c = std::get<ConeShape>(object.shape);
            if (c.apexRadius > c.baseRadius) Fail("its APEX Radius is larger than its BASE one");
            BeginPrimitive(object);
            Vec(c.base, -kCoordMax, kCoordMax, "BASE");
            Num(c.baseRadius, kRoundoff, kSizeMax, "BASE Radius");
            Vec(c.apex, -kCoordMax, kCoordMax, "APEX");
            Num(c.apexRadius, kRoundoff, kSizeMax, "APEX Radius");
            break;
        }
        case ObjectKind::Polygon:
        case ObjectKind::Patch:
        case ObjectKind::Triangle:
            return WriteBlocks(object);
        case ObjectKind::Text:
            return WriteText(object, std::get<TextShape>(object.shape));
        case ObjectKind::Csg:
        case ObjectKind::List:
            return WriteGroup(object);
    }
    EndLine();
    FinishObject(object);
}

void SffWriter::BeginPrimitive(const Object& object, bool perVertexSurfaces) {
    Int(static_cast<int>(object.kind));
    SurfaceRef(perVertexSurfaces ? -1 : object.surface, perVertexSurfaces, "SURFACE ID");
    Num(object.refraction, 1.0, kRefractionMax, "REFRACTION factor");
}

// Surface index 0 and a refraction below 1 make a group's members keep their own.
void SffWriter::WriteGroup(const Object& object) {
    const bool csg = object.kind == ObjectKind::Csg;
    std::vector<std::vector<int>> parts;
    if (csg) {
        const auto& shape = std::get<CsgShape>(object.shape);
        if (shape.left.empty() || shape.right.empty()) Fail("one of its subtrees is empty");
        parts = {shape.left, shape.right};
    } else {
        if (insideList_) Fail("lists cannot be nested");
        parts = {std::get<ListShape>(object.shape).members};
        if (parts[0].size() < 2) Fail("a list needs at least 2 objects");
    }
    const int id = static_cast<int>(object.kind);
    Int(id);
    Int(0);
    SurfaceRef(object.surface, true, "SURFACE ID");
    Num(object.refraction, 0.0, kRefractionMax, "REFRACTION factor");
    if (csg) Int(static_cast<int>(std::get<CsgShape>(object.shape).op));
    EndLine();
    FinishObject(object);
    const bool outer = insideList_;
    insideList_ = outer || !csg;
    for (size_t part = 0; part < parts.size(); ++part) {
        for (int member : parts[part]) WriteObject(member);
        out_ << id << ' ' << part + 1 << '\n';  // CSG: 66 1 between the subtrees, 66 2 after
    }
    insideList_ = outer;
}

// rtrace aborts (double free) on a transformation of a block that makes several primitives
// (sff.md §19.1), so such a block is written as one transformed block per primitive.
void SffWriter::WriteBlocks(const Object& object) {
    if (const auto* b = std::get_if<PolygonBlock>(&object.shape)) {
        if (!object.transform || b->polygons.size() == 1)
            return WriteIndexedBlock(object, b->vertices, b->polygons, false);
        for (const auto& polygon : b->polygons)
            WriteIndexedBlock(object, b->vertices, std::vector<std::vector<int>>{polygon}, true);
    } else if (const auto* b = std::get_if<PatchBlock>(&object.shape)) {
        if (!object.transform || b->patches.size() == 1)
            return WriteIndexedBlock(object, b->vertices, b->patches, false);
        for (const auto& patch : b->patches)
            WriteIndexedBlock(object, b->vertices, std::vector<std::array<int, 12>>{patch}, true);
    } else {
        const auto& block = std::get<TriangleBlock>(object.shape);
        if (!object.transform || block.triangles.size() == 1) return WriteTriangles(object, block);
        for (const TriangleRecord& t : block.triangles)
            WriteTriangles(object, TriangleBlock{block.perVertexSurfaces, {t}});
    }
}

// Index lines, an empty line, vertex lines, an empty line. rtrace reads exactly as many vertex
// lines as the highest index names; with `compact`, only the vertices the lists use are kept.
template <typename IndexList>
void SffWriter::WriteIndexedBlock(const Object& object, const std::vector<Vec3>& pool,
                                  std::vector<IndexList> lists, bool compact) {
    std::vector<int> renumbered(pool.size(), -1);
    std::vector<Vec3> vertices;
    int highest = 0;
    for (IndexList& list : lists)
        for (int& index : list) {
            if (index < 0 || index >= static_cast<int>(pool.size()))
                Fail("a VERTEX ID is outside its block's " + std::to_string(pool.size()) +
                     " vertices");
            if (compact) {
                if (renumbered[index] < 0) {
                    renumbered[index] = static_cast<int>(vertices.size());
                    vertices.push_back(pool[index]);
                }
                index = renumbered[index];
            }
            highest = std::max(highest, index + 1);
        }
    if (!compact) vertices.assign(pool.begin(), pool.begin() + highest);
    const Vec3 scale = ExactScale(vertices);
    BeginPrimitive(object);
    Vec(Vec3(0.0), -kCoordMax, kCoordMax, "ORIGIN");
    Vec(scale, 0.0, kScaleMax, "SCALE");
    Word("-");
    EndLine();
    for (const IndexList& list : lists) {
        if constexpr (std::is_same_v<IndexList, std::vector<int>>) {
            if (list.size() < 3) Fail("a polygon has fewer than 3 vertices");
            Int(static_cast<long>(list.size()));
        }
        for (int index : list) Int(index + 1);
        EndLine();
    }
    EmptyLine();
    for (const Vec3& v : vertices) {
        Vec(v / scale, -kCoordMax, kCoordMax, "VERTEX");
        EndLine();
    }
    EmptyLine();
    FinishObject(object);
}

void SffWriter::WriteTriangles(const Object& object, const TriangleBlock& block) {
    std::vector<Vec3> points;
    for (const TriangleRecord& t : block.triangles)
        points.insert(points.end(), t.position.begin(), t.position.end());
    const Vec3 scale = ExactScale(points);
    BeginPrimitive(object, block.perVertexSurfaces);
    Vec(Vec3(0.0), -kCoordMax, kCoordMax, "ORIGIN");
    Vec(scale, 0.0, kScaleMax, "SCALE");
    Word("-");
    EndLine();
    for (const TriangleRecord& t : block.triangles) {
        for (int i = 0; i < 3; ++i) {
            Vec(t.position[i] / scale, -kCoordMax, kCoordMax, "VERTEX Coord");
            if (glm::length(t.normal[i]) < kRoundoff) Fail("a VERTEX Normal is zero");
            Vec(t.normal[i], -kCoordMax, kCoordMax, "VERTEX Normal");
        }
        if (block.perVertexSurfaces)
            for (int i = 0; i < 3; ++i) SurfaceRef(t.surface[i], false, "VERTEX SURFACE ID");
        EndLine();
    }
    EmptyLine();
    FinishObject(object);
}

// rtrace reads an AT string up to its first closing quote, and ends an inline command list at
// the first empty line after a command.
void SffWriter::WriteText(const Object& object, const TextShape& text) {
    if (text.commands.empty()) Fail("a text object without commands cannot be written inline");
    BeginPrimitive(object);
    Word("-");
    EndLine();
    for (const TextCommand& cmd : text.commands) {
        const sff::TextCommandRecord& record = sff::TextCommandRecordOf(cmd.kind);
        if (static_cast<int>(cmd.numbers.size()) != record.numbers)
            Fail(std::string("a ") + record.word + " command takes " +
                 std::to_string(record.numbers) + " numbers");
        Word(record.word);
        for (double v : cmd.numbers) Num(v, -kCoordMax, kCoordMax, record.word);
        if (cmd.kind == TextCommand::Kind::Font || cmd.kind == TextCommand::Kind::Encoding)
            FileName(cmd.text, kTextNameMax, record.word);
        if (cmd.kind == TextCommand::Kind::At) {
            if (cmd.text.find_first_of("\"\n") != std::string::npos)
                Fail("its AT string holds a quote or a line end");
            Word('"' + cmd.text + '"');
        }
        EndLine();
    }
    EmptyLine();
    FinishObject(object);
}

void SffWriter::WriteMatrix(const Mat4& m) {
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            Num(m.m[r][c], -kCoordMax, kCoordMax,
                std::string("TRANSFORM ") + "XYZW"[c] + std::to_string(r));
}

// The composed transformation as one record 65, then the textures as records 64, in the
// order they apply.
void SffWriter::FinishObject(const Object& object) {
    const int number = ++written_;
    if (object.transform) {
        // The reader tests each record for invertibility; factors that pass may compose to a
        // matrix that does not, which would not read back.
        if (!object.transform->Inverse())
            Fail("its transformations compose to a singular matrix (each alone is invertible)");
        Int(sff::kTransformationRecord);
        Int(number);
        WriteMatrix(*object.transform);
        EndLine();
    }
    const FileLoc loc = loc_;
    const std::string what = what_;
    for (int texture : object.textures) WriteTexture(texture, number);
    About(loc, what);  // a split block's next piece
}

void SffWriter::WriteTexture(int index, int objectNumber) {
    const Texture& t = scene_.textures.at(index);
    About(t.loc, "TEXTURE " + std::to_string(index + 1) + " (" + TextureTypeName(t.type) + ")");
    const sff::TextureRecord& record = sff::TextureRecordOf(t.type);
    Int(sff::kTextureRecord);
    Int(static_cast<int>(t.type));
    Int(objectNumber);
    WriteMatrix(t.matrix.value_or(Mat4{}));  // all zeros: no matrix
    const size_t count = sff::TextureNumbers(t);
    if (t.params.size() != count)
        Fail("it has " + std::to_string(t.params.size()) + " numbers after its matrix, not " +
             std::to_string(count));
    for (size_t i = 0; i < count; ++i)
        Num(t.params[i], record.numbers[i].lo, record.numbers[i].hi,
            "number " + std::to_string(i + 1));
    if (record.surface) SurfaceRef(t.surface, false, "SURFACE ID");
    if (record.file == sff::TextureFile::ColorMap) {
        if (t.colorMap)
            FileName(t.colorMap->file, kNameMax, "COLOR MAP");
        else
            Word("-");
    }
    if (record.file == sff::TextureFile::Image) FileName(t.imageFile, kNameMax, "IMAGE MAP");
    EndLine();
}

}  // namespace

void WriteSff(const Scene& scene, std::ostream& out) {
    SffWriter(scene, out).Write();
}

void WriteSffFile(const Scene& scene, const std::string& path) {
    std::ostringstream text;
    WriteSff(scene, text);  // every check passes before anything is written
    if (path == "-") {
        std::cout << text.str() << std::flush;
        if (!std::cout) throw OutputError("standard output: cannot write the scene");
        return;
    }
    StagedFiles staged;
    const std::string temp = staged.Stage(path);
    std::ofstream file(temp, std::ios::binary | std::ios::trunc);
    file << text.str();
    file.close();
    if (!file) throw OutputError::CannotWrite(path, std::strerror(errno));
    staged.Commit();
}

}  // namespace sfft
