#include "sff/reader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <new>
#include <sstream>

#include "scene/sff_schema.h"
#include "sff/lexer.h"
#include "util/text_file.h"

namespace sfft {

namespace {

using sff::kCoordMax;
using sff::kRoundoff;
using sff::kScaleMax;
using sff::kSizeMax;
// Lists are reserved at the size their counts promise, up to this: a count is only a claim
// until the file holds that many records.
constexpr int kMaxReserve = 4096;

class SffReader {
  public:
    SffReader(SffLexer& lexer, std::string baseDir, const ReaderOptions& options,
              Warnings* warnings)
        : lex_(lexer), baseDir_(std::move(baseDir)), options_(options), warnings_(warnings) {}

    Scene Read();

  private:
    void ReadView();
    void ReadLight();
    void ReadSurface();
    void ReadObjects();
    void ReadTextureSection();
    void ReadPrimitive(int id);
    void ReadTexture(bool inlineRecord);
    void ReadTransformation();
    void ReadCsg();
    void ReadList();

    SphereShape ReadSphere();
    BoxShape ReadBox();
    ConeShape ReadCone();
    PolygonBlock ReadPolygonBlock(SffLexer& data, const Vec3& origin, const Vec3& scale);
    TriangleBlock ReadTriangleBlock(SffLexer& data, const Vec3& origin, const Vec3& scale,
                                    bool perVertexSurfaces);
    PatchBlock ReadPatchBlock(SffLexer& data, const Vec3& origin, const Vec3& scale);
    TextShape ReadTextCommands(SffLexer& data);
    // The vertex lines of a block whose indices reach `needed`, the highest at `neededAt`.
    std::vector<Vec3> ReadVertexPool(SffLexer& data, const char* kind, int needed,
                                     const FileLoc& neededAt, const Vec3& origin,
                                     const Vec3& scale);
    ColorMap ReadColorMap(const std::string& name);

    Vec3 ReadVec3(SffLexer& lex, const FieldName& what, double lo, double hi, const char* x = "X",
                  const char* y = "Y", const char* z = "Z");
    // A record of one vector on a line of its own (the eye point, a colour map entry).
    Vec3 ReadVectorLine(SffLexer& lex, const char* what, double lo, double hi, const char* x = "X",
                        const char* y = "Y", const char* z = "Z");
    Mat4 ReadMatrix(SffLexer& lex, bool* allZero);
    int SurfaceIndex(SffLexer& lex, const FieldName& what, bool allowZero);
    int ObjectRef(const std::string& what, bool zeroIsLatest);
    // Opens the data file of a block: the scene itself for "-", else a file looked up beside
    // the scene, then in the working directory.
    // `at` is the lexer that has just read the name.
    std::unique_ptr<SffLexer> OpenData(const std::string& name, const std::string& what,
                                       const SffLexer& at);
    // The file a data file name refers to; fails at `at`'s read position when there is none or
    // it is not a regular file.
    std::string Resolve(const std::string& name, const std::string& what, const SffLexer& at) const;
    int AddObject(Object object);
    // Adds a CSG tree or list and makes it the group that takes the objects that follow.
    void BeginGroup(Object object);

    SffLexer& lex_;
    std::string baseDir_;
    ReaderOptions options_;
    Warnings* warnings_;
    Scene scene_;

    // Open CSG trees and lists, innermost last.
    struct OpenGroup {
        int object;
        bool right = false;  // CSG: after "66 1"
    };
    std::vector<OpenGroup> groups_;
};

FieldName ShapeWhat(const char* kind, const char* field) {
    return FieldName("OBJECT (") + kind + ") " + field;
}

Vec3 SffReader::ReadVec3(SffLexer& lex, const FieldName& what, double lo, double hi, const char* x,
                         const char* y, const char* z) {
    Vec3 v;
    v.x = lex.Number(what + " " + x, lo, hi);
    v.y = lex.Number(what + " " + y, lo, hi);
    v.z = lex.Number(what + " " + z, lo, hi);
    return v;
}

Vec3 SffReader::ReadVectorLine(SffLexer& lex, const char* what, double lo, double hi, const char* x,
                               const char* y, const char* z) {
    lex.BeginRecord(what, 3);
    const Vec3 v = ReadVec3(lex, what, lo, hi, x, y, z);
    lex.Advance();
    return v;
}

Scene SffReader::Read() {
    scene_.file = lex_.FileName();
    lex_.Advance();  // title line
    ReadView();

    if (lex_.AtEnd()) lex_.FailAtEnd("the file ends before its Lights section");
    lex_.Advance();  // lights header
    while (!lex_.AtListEnd()) ReadLight();
    lex_.EndList();

    if (lex_.AtEnd()) lex_.FailAtEnd("the file ends before its Surfaces section");
    lex_.Advance();  // surfaces header
    while (!lex_.AtListEnd()) ReadSurface();
    if (scene_.surfaces.empty()) lex_.Fail("no SURFACES: the Surfaces section is empty");
    lex_.EndList();

    if (lex_.AtEnd()) lex_.FailAtEnd("the file ends before its Objects section");
    lex_.Advance();  // objects header
    ReadObjects();
    ReadTextureSection();
    return std::move(scene_);
}

void SffReader::ReadView() {
    Camera& cam = scene_.camera;
    cam.loc = lex_.Loc();
    cam.eye = ReadVectorLine(lex_, "EYE POINT", -kCoordMax, kCoordMax);
    cam.look = ReadVectorLine(lex_, "LOOK POINT", -kCoordMax, kCoordMax);
    const FileLoc upLoc = lex_.Loc();
    cam.up = ReadVectorLine(lex_, "UP VECTOR", -kCoordMax, kCoordMax);
    cam.anglesLoc = lex_.Loc();
    lex_.BeginRecord("VIEW Angles", 2);
    cam.halfAngleX = lex_.Number("HORIZONTAL VIEW Angle", sff::kViewAngleMin, sff::kViewAngleMax);
    cam.halfAngleY = lex_.Number("VERTICAL VIEW Angle", sff::kViewAngleMin, sff::kViewAngleMax);
    lex_.Advance();
    CheckView(cam, upLoc);

    lex_.Advance();  // colours header
    scene_.background = ReadVectorLine(lex_, "BACK COLOR", 0.0, 1.0, "Red", "Green", "Blue");
    scene_.ambient = ReadVectorLine(lex_, "LIGHT AMBIENT", 0.0, 1.0, "Red", "Green", "Blue");
}

void SffReader::ReadLight() {
    Light light;
    light.loc = lex_.Loc();
    lex_.BeginRecord();
    const int type = lex_.Integer("LIGHT ID", 1, 255);
    if (type > 4) lex_.Fail("invalid LIGHT ID " + std::to_string(type) + " (types are 1 to 4)");
    light.type = static_cast<LightType>(type);
    const sff::LightRecord& record = sff::LightRecordOf(light.type);
    lex_.DescribeRecord(record.name, record.numbers);
    light.position = ReadVec3(lex_, "LIGHT", -kCoordMax, kCoordMax);
    const char* channel[3] = {"Red", "Green", "Blue"};
    for (int c = 0; c < 3; ++c) {
        const double value = lex_.Number(FieldName("LIGHT BRIGHTNESS ") + channel[c],
                                         -sff::kBrightnessMax, sff::kBrightnessMax);
        light.brightness[c] = std::fabs(value);
        light.attenuated[c] = value >= 0.0;
    }
    switch (light.type) {
        case LightType::Point:
            break;
        case LightType::Spot: {
            const Vec3 dir = ReadVec3(lex_, "LIGHT VECTOR", -kCoordMax, kCoordMax);
            if (glm::length(dir) <= kRoundoff)
                lex_.Fail("no LIGHT Vector: the spot direction is zero");
            light.direction = glm::normalize(dir);
            light.angle = lex_.Number("LIGHT ILLUMINATION Angle", 0.0, sff::kSpotAngleMax);
            light.factor = lex_.Number("LIGHT LIGHTING Factor", 1.0, sff::kSpotFactorMax);
            break;
        }
        case LightType::Extended:
            light.radius = lex_.Number("LIGHT Radius", 0.0, kCoordMax);
            light.samples = lex_.Integer("LIGHT Samples", 1.0, sff::kLightSamplesMax);
            break;
        case LightType::Planar:
            light.vector1 = ReadVec3(lex_, "LIGHT VECTOR1", -kCoordMax, kCoordMax);
            if (glm::length(light.vector1) <= kRoundoff)
                lex_.Fail("no LIGHT1 Vector: the planar light's first vector is zero");
            light.vector2 = ReadVec3(lex_, "LIGHT VECTOR2", -kCoordMax, kCoordMax);
            light.samples1 = lex_.Integer("LIGHT VECTOR1 Samples", 1.0, sff::kLightSamplesMax);
            light.samples2 = lex_.Integer("LIGHT VECTOR2 Samples", 0.0, sff::kLightSamplesMax);
            break;
    }
    lex_.Advance();
    scene_.lights.push_back(light);
}

void SffReader::ReadSurface() {
    const FileLoc loc = lex_.Loc();
    lex_.BeginRecord();
    const int type = lex_.Integer("SURFACE ID", 1, 255);
    if (type > 2) lex_.Fail("invalid SURFACE ID " + std::to_string(type) + " (types are 1 and 2)");
    const sff::SurfaceRecord& record = sff::SurfaceRecordOf(type);
    lex_.DescribeRecord(record.name, static_cast<long long>(record.numbers.size()) + 1);
    std::vector<double> written;
    written.reserve(record.numbers.size());
    for (const sff::Field& field : record.numbers)
        written.push_back(lex_.Number(field.name, field.lo, field.hi));
    lex_.Advance();
    scene_.surfaces.push_back(sff::SurfaceOfRecord(type, std::move(written), loc));
}

int SffReader::SurfaceIndex(SffLexer& lex, const FieldName& what, bool allowZero) {
    const double count = static_cast<double>(scene_.surfaces.size());
    return lex.Integer(what, allowZero ? 0.0 : 1.0, count) - 1;
}

void SffReader::BeginGroup(Object object) {
    if (groups_.size() >= static_cast<size_t>(kMaxGroupNesting))
        throw InputError(object.loc, "too many CSG LEVELS: CSG trees and lists nest at most " +
                                         std::to_string(kMaxGroupNesting) + " levels deep");
    const int index = AddObject(std::move(object));
    groups_.push_back({index, false});
}

int SffReader::AddObject(Object object) {
    const int index = static_cast<int>(scene_.objects.size());
    if (groups_.empty()) {
        scene_.roots.push_back(index);
    } else {
        OpenGroup& group = groups_.back();
        object.parent = group.object;
        Shape& shape = scene_.objects[group.object].shape;
        if (auto* csg = std::get_if<CsgShape>(&shape))
            (group.right ? csg->right : csg->left).push_back(index);
        else
            std::get<ListShape>(shape).members.push_back(index);
    }
    scene_.objects.push_back(std::move(object));
    return index;
}

void SffReader::ReadObjects() {
    // Each object takes a line at least: room for them all, so that the vector never doubles,
    // since at the largest scenes its last doubling was the run's peak memory (measured in
    // docs/performance.md). Only the part that is filled becomes resident.
    try {
        scene_.objects.reserve(scene_.objects.size() + lex_.LinesLeft());
    } catch (const std::bad_alloc&) {
    }
    while (!lex_.AtListEnd()) {
        const FileLoc loc = lex_.Loc();
        lex_.BeginRecord();
        const int id = lex_.Integer("OBJECT ID", 1, 255);
        switch (id) {
            case sff::kTextureRecord:
                if (options_.textures == TextureMode::Auto ||
                    options_.textures == TextureMode::Inline)
                    ReadTexture(true);
                else
                    lex_.Advance();
                break;
            case sff::kTransformationRecord:
                ReadTransformation();
                break;
            case static_cast<int>(ObjectKind::Csg):
                ReadCsg();
                break;
            case static_cast<int>(ObjectKind::List):
                ReadList();
                break;
            default:
                if (id > static_cast<int>(ObjectKind::Text))
                    throw InputError(loc, "invalid OBJECT ID " + std::to_string(id) +
                                              " (objects are 1 to 7, 64 to 67)");
                ReadPrimitive(id);
        }
    }
    if (scene_.objects.empty()) lex_.Fail("no OBJECTS: the Objects section is empty");
    if (!groups_.empty()) {
        const Object& open = scene_.objects[groups_.back().object];
        throw InputError(open.loc, open.kind == ObjectKind::Csg
                                       ? "incomplete CSG OBJECT(S): this CSG tree has no end"
                                       : "incomplete LIST of OBJECT(S): this list has no end");
    }
}

void SffReader::ReadTextureSection() {
    const TextureMode mode = options_.textures;
    if (mode == TextureMode::None || mode == TextureMode::Inline) return;
    const FileLoc objectsEnd = lex_.Loc();
    lex_.EndList();
    if (lex_.AtEnd()) {
        if (mode == TextureMode::Section)
            throw InputError(objectsEnd, "t2 asks for a Textures section, but the file ends here");
        return;
    }
    lex_.Advance();                                                         // textures header
    if (mode == TextureMode::Auto && !lex_.LineStartsWithNumber()) return;  // e.g. "End"
    while (!lex_.AtListEnd()) ReadTexture(false);
}

void SffReader::ReadPrimitive(int id) {
    Object object;
    object.loc = lex_.Loc();
    object.kind = static_cast<ObjectKind>(id);
    const sff::PrimitiveRecord& record = sff::PrimitiveRecordOf(object.kind);
    const char* kind = record.name;
    lex_.DescribeRecord(record.record, record.numbers, record.dataFile ? "file name" : nullptr);
    object.surface =
        SurfaceIndex(lex_, ShapeWhat(kind, "SURFACE ID"), object.kind == ObjectKind::Triangle);
    object.refraction = lex_.Number(ShapeWhat(kind, "REFRACTION factor"), 1.0, sff::kRefractionMax);
    switch (object.kind) {
        case ObjectKind::Sphere:
            object.shape = ReadSphere();
            lex_.Advance();
            break;
        case ObjectKind::Box:
            object.shape = ReadBox();
            lex_.Advance();
            break;
        case ObjectKind::Cone:
            object.shape = ReadCone();
            lex_.Advance();
            break;
        case ObjectKind::Polygon:
        case ObjectKind::Triangle:
        case ObjectKind::Patch: {
            const Vec3 origin = ReadVec3(lex_, ShapeWhat(kind, "ORIGIN"), -kCoordMax, kCoordMax);
            const Vec3 scale = ReadVec3(lex_, ShapeWhat(kind, "SCALE"), 0.0, kScaleMax);
            const std::string name = lex_.Token(ShapeWhat(kind, "file name (or -)"));
            auto data = OpenData(name, kind, lex_);
            lex_.Advance();
            SffLexer& in = data ? *data : lex_;
            try {
                if (object.kind == ObjectKind::Polygon)
                    object.shape = ReadPolygonBlock(in, origin, scale);
                else if (object.kind == ObjectKind::Patch)
                    object.shape = ReadPatchBlock(in, origin, scale);
                else
                    object.shape = ReadTriangleBlock(in, origin, scale, object.surface < 0);
            } catch (const InputError& e) {
                if (!data) throw;
                const InputError inData = data->NamingReadOn(e);
                throw InputError(inData.Loc(), inData.Message() +
                                                   " (in the data of the object at " +
                                                   object.loc.ToString() + ")");
            }
            if (!data) lex_.EndList();
            break;
        }
        case ObjectKind::Text: {
            const std::string name = lex_.Token(ShapeWhat(kind, "file name (or -)"));
            auto data = OpenData(name, kind, lex_);
            lex_.Advance();
            TextShape text = ReadTextCommands(data ? *data : lex_);
            text.commandFile = name;
            object.shape = std::move(text);
            if (!data) lex_.EndList();
            break;
        }
        default:
            break;
    }
    AddObject(std::move(object));
}

SphereShape SffReader::ReadSphere() {
    SphereShape s;
    s.center = ReadVec3(lex_, "OBJECT (SPHERE) CENTER", -kCoordMax, kCoordMax);
    s.radius = lex_.Number("OBJECT (SPHERE) Radius", kRoundoff, kSizeMax);
    return s;
}

BoxShape SffReader::ReadBox() {
    BoxShape b;
    b.center = ReadVec3(lex_, "OBJECT (BOX) CENTER", -kCoordMax, kCoordMax);
    b.halfSize = ReadVec3(lex_, "OBJECT (BOX) SIZE", kRoundoff, kSizeMax);
    return b;
}

ConeShape SffReader::ReadCone() {
    ConeShape c;
    c.base = ReadVec3(lex_, "OBJECT (CONE) BASE", -kCoordMax, kCoordMax);
    c.baseRadius = lex_.Number("OBJECT (CONE) BASE Radius", kRoundoff, kSizeMax);
    c.apex = ReadVec3(lex_, "OBJECT (CONE) APEX", -kCoordMax, kCoordMax);
    c.apexRadius = lex_.Number("OBJECT (CONE) APEX Radius", kRoundoff, kSizeMax);
    if (c.apexRadius > c.baseRadius)
        lex_.Fail("bad OBJECT (CONE) APEX Radius: " + FormatNumber(c.apexRadius) +
                  " is larger than the base radius " + FormatNumber(c.baseRadius));
    if (glm::length(c.apex - c.base) < kRoundoff)
        lex_.Fail("bad OBJECT (CONE) APEX and BASE: they are the same point");
    return c;
}

std::vector<Vec3> SffReader::ReadVertexPool(SffLexer& data, const char* kind, int needed,
                                            const FileLoc& neededAt, const Vec3& origin,
                                            const Vec3& scale) {
    std::vector<Vec3> vertices;
    vertices.reserve(static_cast<size_t>(std::min(needed, kMaxReserve)));
    const FieldName what = ShapeWhat(kind, "VERTEX");
    data.DescribeRecord(what, 3);
    while (!data.AtListEnd()) {
        if (static_cast<int>(vertices.size()) == needed)
            data.Fail(std::string("too many OBJECT (") + kind + ") VERTEX Coordinates: the " +
                      "indices use " + std::to_string(needed) + " vertices");
        data.BeginRecord();
        const Vec3 v = ReadVec3(data, what, -kCoordMax, kCoordMax);
        vertices.push_back(v * scale + origin);
        data.Advance();
    }
    // Said where the index is: a mistyped index is the likelier mistake than a missing line.
    if (static_cast<int>(vertices.size()) < needed)
        throw InputError(neededAt, std::string("OBJECT (") + kind + ") VERTEX ID " +
                                       std::to_string(needed) + " is beyond the block's " +
                                       std::to_string(vertices.size()) +
                                       " VERTEX Coordinates (not enough of them, or a wrong "
                                       "index)");
    return vertices;
}

PolygonBlock SffReader::ReadPolygonBlock(SffLexer& data, const Vec3& origin, const Vec3& scale) {
    PolygonBlock block;
    int highest = 0;
    FileLoc highestAt;
    while (!data.AtListEnd()) {
        block.polygonLocs.push_back(data.Loc());
        data.BeginRecord();
        const int count = data.Integer("OBJECT (POLYGON) VERTICES Polygon", 3.0, kScaleMax);
        data.DescribeRecord("OBJECT (POLYGON) polygon", count + 1LL);
        const int countLine = data.Loc().line;
        std::vector<int> polygon;
        polygon.reserve(static_cast<size_t>(std::min(count, kMaxReserve)));
        for (int i = 0; i < count; ++i) {
            const int index = data.Integer("OBJECT (POLYGON) VERTEX ID", 1.0, kScaleMax);
            if (options_.strict && data.Loc().line != countLine)
                data.FailAt(countLine, "OBJECT (POLYGON) VERTICES Polygon " +
                                           std::to_string(count) + ", but its line holds " +
                                           std::to_string(i) + " VERTEX IDs");
            if (index > highest) {
                highest = index;
                highestAt = data.Loc();
            }
            polygon.push_back(index - 1);
        }
        block.polygons.push_back(std::move(polygon));
        data.Advance();
    }
    if (block.polygons.empty()) data.Fail("no polygons in the POLYGON block");
    data.EndList();
    block.vertices = ReadVertexPool(data, "POLYGON", highest, highestAt, origin, scale);
    return block;
}

PatchBlock SffReader::ReadPatchBlock(SffLexer& data, const Vec3& origin, const Vec3& scale) {
    PatchBlock block;
    int highest = 0;
    FileLoc highestAt;
    std::array<int, 12> patch;
    data.DescribeRecord("OBJECT (PATCH) patch", patch.size());
    while (!data.AtListEnd()) {
        block.patchLocs.push_back(data.Loc());
        data.BeginRecord();
        for (int& index : patch) {
            index = data.Integer("OBJECT (PATCH) VERTEX ID", 1.0, kScaleMax);
            if (index > highest) {
                highest = index;
                highestAt = data.Loc();
            }
            --index;
        }
        block.patches.push_back(patch);
        data.Advance();
    }
    if (block.patches.empty()) data.Fail("no patches in the PATCH block");
    data.EndList();
    block.vertices = ReadVertexPool(data, "PATCH", highest, highestAt, origin, scale);
    return block;
}

TriangleBlock SffReader::ReadTriangleBlock(SffLexer& data, const Vec3& origin, const Vec3& scale,
                                           bool perVertexSurfaces) {
    TriangleBlock block;
    block.perVertexSurfaces = perVertexSurfaces;
    data.DescribeRecord("OBJECT (TRIANGLE) triangle", perVertexSurfaces ? 21 : 18);
    while (!data.AtListEnd()) {
        TriangleRecord t;
        t.loc = data.Loc();
        data.BeginRecord();
        for (int i = 0; i < 3; ++i) {
            t.position[i] =
                ReadVec3(data, "OBJECT (TRIANGLE) VERTEX Coord", -kCoordMax, kCoordMax) * scale +
                origin;
            t.normal[i] = ReadVec3(data, "OBJECT (TRIANGLE) VERTEX Normal", -kCoordMax, kCoordMax);
            if (glm::length(t.normal[i]) < kRoundoff)
                data.Fail("no OBJECT (TRIANGLE) VERTEX Normal: vertex " + std::to_string(i + 1) +
                          " has a zero normal");
        }
        if (perVertexSurfaces)
            for (int i = 0; i < 3; ++i)
                t.surface[i] = SurfaceIndex(
                    data, "OBJECT (TRIANGLE) VERTEX " + std::to_string(i + 1) + " SURFACE ID",
                    false);
        data.Advance();
        block.triangles.push_back(t);
    }
    if (block.triangles.empty()) data.Fail("no triangles in the TRIANGLE block");
    return block;
}

TextShape SffReader::ReadTextCommands(SffLexer& data) {
    TextShape text;
    while (!data.AtListEnd(false)) {
        TextCommand cmd;
        cmd.loc = data.Loc();
        std::string word = data.Token("TEXT command");
        std::transform(word.begin(), word.end(), word.begin(),
                       [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
        const std::vector<sff::TextCommandRecord>& records = sff::TextCommandRecords();
        const auto record =
            std::find_if(records.begin(), records.end(),
                         [&](const sff::TextCommandRecord& r) { return word == r.word; });
        if (record == records.end()) {
            std::string known;
            for (const sff::TextCommandRecord& r : records)
                known += (known.empty() ? "" : ", ") + std::string(r.word);
            data.Fail("unknown TEXT command '" + Excerpt(word) + "' (" + known + ")");
        }
        cmd.kind = record->kind;
        // The command's numbers are a record that starts after its word.
        const FieldName what = FieldName("TEXT ") + record->word;
        data.BeginRecord(what, record->numbers, record->alsoNeeds);
        for (int i = 0; i < record->numbers; ++i)
            cmd.numbers.push_back(data.Number(what, -kCoordMax, kCoordMax));
        if (cmd.kind == TextCommand::Kind::Font || cmd.kind == TextCommand::Kind::Encoding) {
            cmd.text = Resolve(data.Token(what + " file name"), word, data);
        } else if (cmd.kind == TextCommand::Kind::At) {
            // The string runs from the first '"' to the last one on the line, blanks kept.
            const std::string line = data.RestOfLine();
            const size_t open = line.find('"'), close = line.rfind('"');
            if (open == std::string::npos)
                data.Fail("bad TEXT AT string: expected a quoted string");
            if (close == open) data.Fail("bad TEXT AT string: the closing quote is missing");
            cmd.text = line.substr(open + 1, close - open - 1);
        }
        data.Advance();
        text.commands.push_back(std::move(cmd));
    }
    return text;
}

int SffReader::ObjectRef(const std::string& what, bool zeroIsLatest) {
    const int count = static_cast<int>(scene_.objects.size());
    if (count == 0) lex_.Fail("no OBJECTS before " + what);
    const int ref = lex_.Integer(what + " OBJECT ID", zeroIsLatest ? 0.0 : 1.0, count);
    return ref == 0 ? count - 1 : ref - 1;
}

Mat4 SffReader::ReadMatrix(SffLexer& lex, bool* allZero) {
    Mat4 m;
    *allZero = true;
    const char* axis = "XYZW";
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
            m.m[r][c] = lex.Number(std::string("TRANSFORM ") + axis[c] + std::to_string(r),
                                   -kCoordMax, kCoordMax);
            *allZero = *allZero && std::fabs(m.m[r][c]) < kRoundoff;
        }
    return m;
}

void SffReader::ReadTransformation() {
    const FileLoc loc = lex_.Loc();
    lex_.DescribeRecord("TRANSFORMATION", 18);
    const int target = ObjectRef("TRANSFORMATION", true);
    bool allZero = false;
    const Mat4 m = ReadMatrix(lex_, &allZero);
    if (!allZero && !m.Inverse()) lex_.Fail("TRANSFORMATION Matrix not invertible (singular)");
    lex_.Advance();
    if (allZero) return;  // the reference ignores an all-zero matrix
    Object& object = scene_.objects[target];
    object.transform = object.transform ? m * *object.transform : m;
    object.transformLocs.push_back(loc);
}

void SffReader::ReadCsg() {
    const FileLoc loc = lex_.Loc();
    lex_.DescribeRecord("OBJECT (CSG)", 2);
    const int code = lex_.Integer("CSG CODE", 0.0, 2.0);
    if (code == 0) {
        lex_.DescribeRecord("OBJECT (CSG)", 5);
        Object object;
        object.loc = loc;
        object.kind = ObjectKind::Csg;
        object.surface = SurfaceIndex(lex_, "OBJECT (CSG) SURFACE ID", true);
        object.refraction = lex_.Number("OBJECT (CSG) REFRACTION factor", 0.0, sff::kRefractionMax);
        CsgShape csg;
        csg.op = static_cast<CsgOp>(lex_.Integer("OBJECT (CSG) OPERATION", 0.0, 2.0));
        object.shape = csg;
        lex_.Advance();
        BeginGroup(std::move(object));
        return;
    }
    if (groups_.empty() || scene_.objects[groups_.back().object].kind != ObjectKind::Csg)
        lex_.Fail(code == 1 ? "CSG next (66 1) outside a CSG tree"
                            : "CSG end (66 2) outside a CSG tree");
    OpenGroup& group = groups_.back();
    const CsgShape& csg = std::get<CsgShape>(scene_.objects[group.object].shape);
    if (code == 1) {
        if (group.right) lex_.Fail("invalid CSG NODE (already has right subtree)");
        if (csg.left.empty()) lex_.Fail("invalid CSG NODE (empty left subtree)");
        group.right = true;
    } else {
        if (!group.right) lex_.Fail("invalid CSG NODE (no right subtree)");
        if (csg.right.empty()) lex_.Fail("invalid CSG NODE (empty right subtree)");
        groups_.pop_back();
    }
    lex_.Advance();
}

void SffReader::ReadList() {
    const FileLoc loc = lex_.Loc();
    lex_.DescribeRecord("OBJECT (LIST)", 2);
    const int code = lex_.Integer("LIST CODE", 0.0, 1.0);
    if (code == 0) {
        lex_.DescribeRecord("OBJECT (LIST)", 4);
        for (const OpenGroup& g : groups_)
            if (scene_.objects[g.object].kind == ObjectKind::List)
                lex_.Fail("too many LIST LEVELS: lists cannot be nested");
        Object object;
        object.loc = loc;
        object.kind = ObjectKind::List;
        object.surface = SurfaceIndex(lex_, "OBJECT (LIST) SURFACE ID", true);
        object.refraction =
            lex_.Number("OBJECT (LIST) REFRACTION factor", 0.0, sff::kRefractionMax);
        object.shape = ListShape{};
        lex_.Advance();
        BeginGroup(std::move(object));
        return;
    }
    if (groups_.empty() || scene_.objects[groups_.back().object].kind != ObjectKind::List)
        lex_.Fail("no LIST: list end (67 1) outside a list");
    const Object& list = scene_.objects[groups_.back().object];
    if (std::get<ListShape>(list.shape).members.size() < 2)
        lex_.Fail("invalid LIST (must have at least 2 OBJECTS)");
    groups_.pop_back();
    lex_.Advance();
}

void SffReader::ReadTexture(bool inlineRecord) {
    Texture t;
    t.loc = lex_.Loc();
    t.inlineRecord = inlineRecord;
    if (!inlineRecord) lex_.BeginRecord();
    const int type = lex_.Integer("TEXTURE ID", 0.0, static_cast<double>(TextureType::Bump3));
    t.type = static_cast<TextureType>(type);
    const sff::TextureRecord& record = sff::TextureRecordOf(t.type);
    // The ID (and the 64 of an inline record), the object, the matrix and what follows it.
    const long long numbers = (inlineRecord ? 3 : 2) + 16 +
                              static_cast<long long>(record.numbers.size()) +
                              (record.surface ? 1 : 0);
    lex_.DescribeRecord(FieldName("TEXTURE (") + record.name + ")", numbers,
                        record.file == sff::TextureFile::None ? nullptr : "file name");

    t.object = ObjectRef("TEXTURE", inlineRecord);
    bool allZero = false;
    const Mat4 m = ReadMatrix(lex_, &allZero);
    if (!allZero) {
        if (!m.Inverse())
            lex_.Fail(
                "TEXTURE Matrix not invertible (singular): the record may have one number "
                "too many or too few before or inside its 16 matrix numbers");
        t.matrix = m;
    }
    for (const sff::Field& field : record.numbers) {
        if (!field.axis) {
            t.params.push_back(lex_.Number(field.name, field.lo, field.hi));
            if (record.aloneWhenNegative && t.params[0] < 0.0) break;
            continue;
        }
        // An image map's U and V axes: codes of two different axes.
        const int axis = lex_.Integer(field.name, -kCoordMax, kCoordMax);
        if (axis < field.lo || axis > field.hi)
            lex_.Fail(std::string("bad ") + field.name + " " + std::to_string(axis) +
                      " (1 = X, 2 = Y, 3 = Z)");
        if (!t.params.empty() && record.numbers[t.params.size() - 1].axis &&
            axis == t.params.back())
            lex_.Fail("same IMAGE MAP U and V Axis");
        t.params.push_back(axis);
    }
    if (record.surface) t.surface = SurfaceIndex(lex_, record.surface, false);
    if (record.direction >= 0 &&
        glm::length(Vec3(t.params[record.direction], t.params[record.direction + 1],
                         t.params[record.direction + 2])) < kRoundoff)
        lex_.Fail("no GRADIENT DIRECTION: the direction is zero");
    if (record.file == sff::TextureFile::Image)
        t.imageFile = Resolve(lex_.Token("IMAGE MAP file name"), "IMAGE", lex_);
    if (record.file == sff::TextureFile::ColorMap) {
        const std::string name = lex_.Token("COLOR MAP file name (or -)");
        if (name != "-") t.colorMap = ReadColorMap(name);
    }
    lex_.Advance();
    scene_.objects[t.object].textures.push_back(static_cast<int>(scene_.textures.size()));
    scene_.textures.push_back(std::move(t));
}

ColorMap SffReader::ReadColorMap(const std::string& name) {
    const std::unique_ptr<SffLexer> data = OpenData(name, "COLOR MAP", lex_);
    SffLexer& map = *data;
    ColorMap cm;
    cm.file = map.FileName();
    try {
        for (int i = 0; i < 256; ++i) {
            if (map.AtEnd())
                map.Fail("COLOR MAP has " + std::to_string(i) +
                         " entries; it needs 256 lines of R G B");
            cm.entries.push_back(
                ReadVectorLine(map, "COLOR MAP", 0.0, 255.0, "Red", "Green", "Blue") / 255.0);
        }
    } catch (const InputError& e) {
        throw map.NamingReadOn(e);
    }
    return cm;
}

std::string SffReader::Resolve(const std::string& name, const std::string& what,
                               const SffLexer& at) const {
    namespace fs = std::filesystem;
    const fs::path given(name);
    std::vector<fs::path> places;
    if (given.is_relative() && !baseDir_.empty()) places.push_back(fs::path(baseDir_) / given);
    places.push_back(given);
    for (const fs::path& p : places) {
        std::error_code ec;
        const fs::file_status status = fs::status(p, ec);
        if (!fs::exists(status)) continue;
        // A FIFO or a device would block or never end: data files are files.
        if (!fs::is_regular_file(status))
            at.Fail("unable to open " + what + " (" + name + "): " +
                    (fs::is_directory(status) ? "it is a folder"
                     : fs::is_fifo(status)    ? "it is a FIFO"
                                              : "it is a device or socket") +
                    ", not a regular file");
        return p.string();
    }
    at.Fail("unable to open " + what + " (" + name +
            "): no such file beside the scene or in the working directory");
}

std::unique_ptr<SffLexer> SffReader::OpenData(const std::string& name, const std::string& what,
                                              const SffLexer& at) {
    if (name == "-") return nullptr;
    const std::string path = Resolve(name, what, at);
    auto data = std::make_unique<SffLexer>(path, ReadTextFile(path, at.Loc(), what), warnings_);
    data->SetStrictNumbers(options_.strict);
    return data;
}

}  // namespace

Scene ReadSffText(const std::string& name, std::string text, const std::string& baseDir,
                  const ReaderOptions& options, Warnings* warnings) {
    SffLexer lexer(name, std::move(text), warnings);
    lexer.SetStrictNumbers(options.strict);
    SffReader reader(lexer, baseDir, options, warnings);
    try {
        return reader.Read();
    } catch (const InputError& e) {
        throw lexer.NamingReadOn(e);
    }
}

Scene ReadSffFile(const std::string& path, const ReaderOptions& options, Warnings* warnings) {
    SceneSource in = ReadSceneSource(path, "scene");
    // A scene named without a folder looks its data files up as ./NAME, and messages name them
    // so.
    if (in.folder.empty() && path != "-") in.folder = ".";
    return ReadSffText(in.name, std::move(in.text), in.folder, options, warnings);
}

}  // namespace sfft
