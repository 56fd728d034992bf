#include "nff/nff_reader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <iterator>
#include <numeric>
#include <optional>
#include <string_view>

#include "scene/sff_schema.h"
#include "sff/lexer.h"
#include "sff/reader.h"
#include "util/text_file.h"

namespace sfft {

namespace {

// The SFF limits that still apply after the mapping (sff.md §7, §10).
using sff::kCoordMax;
using sff::kRefractionMax;
using sff::kRoundoff;
using sff::kSizeMax;
// The RTrace writer caps the Phong exponent.
constexpr double kPhongCap = 100.0;
// The SPD library merges polygon vertices closer than its EPSILON2 before writing either file.
constexpr double kSameVertex = 1e-6;
constexpr int kCountMax = 1000000000;

struct Token {
    std::string_view text;
    int line = 0;
};

bool IsBlank(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

// The token at or after `pos`, skipping blanks and '#' comments; false at the end of the text.
bool NextToken(std::string_view text, size_t& pos, int& line, Token* token) {
    while (pos < text.size()) {
        if (text[pos] == '#') {
            while (pos < text.size() && text[pos] != '\n') ++pos;
        } else if (IsBlank(text[pos])) {
            if (text[pos] == '\n') ++line;
            ++pos;
        } else {
            const size_t start = pos;
            while (pos < text.size() && !IsBlank(text[pos]) && text[pos] != '#') ++pos;
            *token = {text.substr(start, pos - start), line};
            return true;
        }
    }
    return false;
}

// The whole token read as a C number (strtod form); non-finite values are returned as such.
std::optional<double> ParseNumber(std::string_view token) {
    const std::string s(token);
    char* end = nullptr;
    const double value = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size()) return std::nullopt;
    return value;
}

void CheckRange(const FileLoc& loc, const std::string& what, double value, double lo, double hi) {
    if (value < lo)
        throw InputError(loc, what + " " + FormatNumber(value) + " is below " + FormatNumber(lo));
    if (value > hi)
        throw InputError(loc, what + " " + FormatNumber(value) + " is above " + FormatNumber(hi));
}

class NffReader {
  public:
    NffReader(std::string name, std::string text, Warnings* warnings)
        : name_(std::make_shared<const std::string>(std::move(name))),
          text_(std::move(text)),
          warnings_(warnings) {
        size_t pos = 0;
        int line = 1;
        Token token;
        while (NextToken(text_, pos, line, &token)) tokens_.push_back(token);
    }

    Scene Read();

  private:
    FileLoc LocOf(const Token& token) const { return {name_, token.line}; }
    // The next token's line, or the last token's at the end of the file.
    FileLoc Loc() const;
    bool AtEnd() const { return next_ == tokens_.size(); }
    bool NextIsNumber() const { return !AtEnd() && ParseNumber(tokens_[next_].text); }
    bool NextIs(std::string_view word) const { return !AtEnd() && tokens_[next_].text == word; }
    const Token& Take(const std::string& what);
    // Starts a record at the token just taken (an entity's keyword, or one of the view's): its
    // name and how many numbers follow the keyword, for the errors of NotANumber.
    void BeginRecord(const char* name, long long numbers);
    // Fails on a word where the current record's next number should be. A word that starts a
    // line means the record ran out of numbers on the lines before (numbers run on over line
    // ends, so a short entity reads on until the next entity's keyword): the error then names
    // the record's first line, what it needs and what its lines hold.
    [[noreturn]] void NotANumber(const Token& token, const std::string& message) const;
    double Number(const std::string& what, FileLoc* loc = nullptr);
    double Number(const std::string& what, double lo, double hi);
    Vec3 Vector(const std::string& what, double lo, double hi);
    int Count(const std::string& what, int lo);
    double Radius(const std::string& what, FileLoc* loc);
    void Keyword(const char* word);
    void Warn(const FileLoc& loc, const std::string& message);
    void Replace(std::optional<FileLoc>& previous, const FileLoc& loc, const char* what);

    void ReadView(const FileLoc& loc);
    void ReadBackground(const FileLoc& loc);
    void ReadLight(const FileLoc& loc);
    void ReadFill(const FileLoc& loc);
    void ReadSphere(const FileLoc& loc);
    void ReadCone(const FileLoc& loc);
    void ReadPolygon(const FileLoc& loc);
    void ReadPatch(const FileLoc& loc);
    void AddObject(ObjectKind kind, const FileLoc& loc, Shape shape);

    std::shared_ptr<const std::string> name_;
    std::string text_;
    std::vector<Token> tokens_;  // views into text_
    size_t next_ = 0;
    struct Record {  // the entity, or the part of the view, being read: see BeginRecord
        const char* name = "";
        size_t keyword = 0;  // the index of its keyword in tokens_
        long long numbers = 0;
    } record_;
    Warnings* warnings_;
    Scene scene_;
    std::optional<FileLoc> viewLoc_, backgroundLoc_;
    double refraction_ = 1.0;  // of the fill in force
};

FileLoc NffReader::Loc() const {
    if (!AtEnd()) return LocOf(tokens_[next_]);
    return {name_, tokens_.empty() ? 1 : tokens_.back().line};
}

const Token& NffReader::Take(const std::string& what) {
    if (AtEnd()) throw InputError(Loc(), "unexpected end of file: expected " + what);
    return tokens_[next_++];
}

void NffReader::BeginRecord(const char* name, long long numbers) {
    record_ = {name, next_ - 1, numbers};
}

void NffReader::NotANumber(const Token& token, const std::string& message) const {
    const size_t at = static_cast<size_t>(&token - tokens_.data());  // after the keyword
    const int firstLine = tokens_[record_.keyword].line, lastLine = tokens_[at - 1].line;
    if (token.line == lastLine) throw InputError(LocOf(token), message);
    const size_t has = at - record_.keyword - 1;
    const std::string lines = firstLine == lastLine ? "line " + std::to_string(firstLine) + " has "
                                                    : "lines " + std::to_string(firstLine) + "-" +
                                                          std::to_string(lastLine) + " have ";
    throw InputError(LocOf(tokens_[record_.keyword]),
                     std::string(record_.name) + " needs " + std::to_string(record_.numbers) +
                         (record_.numbers == 1 ? " number, " : " numbers, ") + lines +
                         std::to_string(has) + "; reading on at line " +
                         std::to_string(token.line) + ": " + message);
}

double NffReader::Number(const std::string& what, FileLoc* loc) {
    const Token& token = Take(what);
    const std::optional<double> value = ParseNumber(token.text);
    if (!value)
        NotANumber(token,
                   "bad " + what + ": expected a number, found '" + Excerpt(token.text) + "'");
    if (!std::isfinite(*value))
        throw InputError(LocOf(token),
                         "bad " + what + ": '" + Excerpt(token.text) + "' is not a finite number");
    if (loc) *loc = LocOf(token);
    return *value;
}

double NffReader::Number(const std::string& what, double lo, double hi) {
    FileLoc loc;
    const double value = Number(what, &loc);
    CheckRange(loc, what, value, lo, hi);
    return value;
}

Vec3 NffReader::Vector(const std::string& what, double lo, double hi) {
    Vec3 v;
    v.x = Number(what + " X", lo, hi);
    v.y = Number(what + " Y", lo, hi);
    v.z = Number(what + " Z", lo, hi);
    return v;
}

int NffReader::Count(const std::string& what, int lo) {
    const Token& token = Take(what);
    const std::string_view t = token.text;
    if (!std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; }))
        NotANumber(token, "bad " + what + ": expected a whole number, found '" + Excerpt(t) + "'");
    const double value = std::strtod(std::string(t).c_str(), nullptr);
    if (value < lo)
        throw InputError(LocOf(token),
                         what + " " + std::string(t) + " is below " + std::to_string(lo));
    if (value > kCountMax) throw InputError(LocOf(token), what + " " + Excerpt(t) + " is too big");
    return static_cast<int>(value);
}

void NffReader::Keyword(const char* word) {
    const std::string quoted = std::string("'") + word + "'";
    const Token& token = Take(quoted + " in the view (v)");
    if (token.text != word)
        throw InputError(LocOf(token), "bad view (v): expected " + quoted + ", found '" +
                                           Excerpt(token.text) + "'");
}

void NffReader::Warn(const FileLoc& loc, const std::string& message) {
    if (warnings_) warnings_->Add(loc, message);
}

Scene NffReader::Read() {
    scene_.file = *name_;
    while (!AtEnd()) {
        const Token& token = tokens_[next_++];
        const FileLoc loc = LocOf(token);
        const std::string_view word = token.text;
        if (word == "v")
            ReadView(loc);
        else if (word == "b")
            ReadBackground(loc);
        else if (word == "l")
            ReadLight(loc);
        else if (word == "f")
            ReadFill(loc);
        else if (word == "s")
            ReadSphere(loc);
        else if (word == "c")
            ReadCone(loc);
        else if (word == "p")
            ReadPolygon(loc);
        else if (word == "pp")
            ReadPatch(loc);
        else if (ParseNumber(word))
            throw InputError(loc, "'" + Excerpt(word) +
                                      "' stands where an NFF entity should start: the entity "
                                      "before it has too many numbers");
        else
            throw InputError(loc, "unknown NFF entity '" + Excerpt(word) +
                                      "' (the entities are v, b, l, f, c, s, p and pp)");
    }
    if (!viewLoc_) throw InputError(Loc(), "no view: the file has no v entity");
    if (scene_.objects.empty())
        throw InputError(Loc(), "no OBJECTS: the file has no sphere, cone, polygon or patch");
    // The RTrace writer pushes every light and object onto the head of a list, so X.sff lists
    // them in reverse order.
    std::reverse(scene_.lights.begin(), scene_.lights.end());
    std::reverse(scene_.objects.begin(), scene_.objects.end());
    scene_.roots.resize(scene_.objects.size());
    std::iota(scene_.roots.begin(), scene_.roots.end(), 0);
    return std::move(scene_);
}

// The RTrace writer keeps only the last view and background.
void NffReader::Replace(std::optional<FileLoc>& previous, const FileLoc& loc, const char* what) {
    if (previous)
        Warn(loc, std::string("this ") + what + " replaces the one at line " +
                      std::to_string(previous->line) + " (the last one is used)");
    previous = loc;
}

void NffReader::ReadView(const FileLoc& loc) {
    Replace(viewLoc_, loc, "view (v)");
    Camera& cam = scene_.camera;
    cam.loc = loc;
    Keyword("from");
    BeginRecord("view (v) from", 3);
    cam.eye = Vector("EYE POINT", -kCoordMax, kCoordMax);
    Keyword("at");
    BeginRecord("view (v) at", 3);
    cam.look = Vector("LOOK POINT", -kCoordMax, kCoordMax);
    Keyword("up");
    BeginRecord("view (v) up", 3);
    const FileLoc upLoc = Loc();
    cam.up = Vector("UP VECTOR", -kCoordMax, kCoordMax);
    Keyword("angle");
    cam.anglesLoc = Loc();
    BeginRecord("view (v) angle", 1);
    // NFF gives the full angle between the outermost corner rays, SFF the half-angles; the
    // aspect is 1, so angle/2 in 0.5..89.5 means angle in 1..179.
    const double angle = Number("view angle", 1.0, 179.0);
    cam.halfAngleX = cam.halfAngleY = angle / 2.0;
    // hither has no SFF counterpart; the resolution is the image size where the command line
    // gives none.
    if (NextIs("hither")) {
        ++next_;
        BeginRecord("view (v) hither", 1);
        Number("view hither");
    }
    if (NextIs("resolution")) {
        ImageSize size;
        size.loc = Loc();
        ++next_;
        BeginRecord("view (v) resolution", 2);
        size.width = Count("view resolution width", 1);
        size.height = Count("view resolution height", 1);
        scene_.imageSize = size;
    }

    CheckView(cam, upLoc);
}

void NffReader::ReadBackground(const FileLoc& loc) {
    Replace(backgroundLoc_, loc, "background (b)");
    BeginRecord("background (b)", 3);
    const char* channel[3] = {"Red", "Green", "Blue"};
    for (int c = 0; c < 3; ++c)
        scene_.background[c] = Number(std::string("BACK COLOR ") + channel[c], 0.0, 1.0);
}

void NffReader::ReadLight(const FileLoc& loc) {
    Light light;
    light.loc = loc;
    BeginRecord("light (l)", 3);  // the colour is optional
    light.position = Vector("LIGHT", -kCoordMax, kCoordMax);
    // The colour is optional; without it the brightness is 1, the intensity the SPD programs
    // give their RTrace output.
    if (NextIsNumber()) {
        const char* channel[3] = {"Red", "Green", "Blue"};
        for (int c = 0; c < 3; ++c) {
            if (!NextIsNumber())
                throw InputError(loc, "light (l) colour: expected 3 numbers (R G B), found " +
                                          std::to_string(c));
            // As in SFF, a negative channel is not attenuated with distance.
            const double value =
                Number(std::string("LIGHT BRIGHTNESS ") + channel[c], -300.0, 300.0);
            light.brightness[c] = std::fabs(value);
            light.attenuated[c] = value >= 0.0;
        }
    }
    scene_.lights.push_back(light);
}

// `f r g b Kd Ks Shine T ior` becomes the type-1 surface the RTrace writer prints:
// `1 r g b Kd Kd Kd Ks Ks Ks min(Shine, 100) 0 T T T`, and the objects that follow get
// refraction max(ior, 1). The SFF ranges apply, so a negative r or g sets the emitter or
// noshadow flag there too.
void NffReader::ReadFill(const FileLoc& loc) {
    BeginRecord("fill (f)", 8);
    const double r = Number("SURFACE COLOR Red", -1.0, 1.0);
    const double g = Number("SURFACE COLOR Green", -1.0, 1.0);
    const double b = Number("SURFACE COLOR Blue", 0.0, 1.0);
    const double kd = Number("SURFACE DIFFUSION", 0.0, 1.0);
    const double ks = Number("SURFACE SPECULARITY", 0.0, 1.0);
    const double shine = Number("SURFACE SPECULARITY PHONG factor", 0.0, HUGE_VAL);
    const double kt = Number("SURFACE TRANSPARENCY", 0.0, 1.0);
    FileLoc iorLoc;
    const double ior = Number("index of refraction", &iorLoc);
    refraction_ = std::max(ior, 1.0);
    CheckRange(iorLoc, "OBJECT REFRACTION factor", refraction_, 1.0, kRefractionMax);
    scene_.surfaces.push_back(sff::SurfaceOfRecord(
        1, {r, g, b, kd, kd, kd, ks, ks, ks, std::min(shine, kPhongCap), 0.0, kt, kt, kt}, loc));
}

void NffReader::AddObject(ObjectKind kind, const FileLoc& loc, Shape shape) {
    if (scene_.surfaces.empty()) {
        // The writer would print surface 0, which rtrace rejects; use a matte white one.
        Warn(loc, "object before any fill (f): it gets a matte white surface");
        scene_.surfaces.push_back(
            sff::SurfaceOfRecord(1, {1, 1, 1, 1, 1, 1, 0, 0, 0, kPhongCap, 0, 0, 0, 0}, loc));
    }
    Object object;
    object.kind = kind;
    object.loc = loc;
    object.surface = static_cast<int>(scene_.surfaces.size()) - 1;
    object.refraction = refraction_;
    object.shape = std::move(shape);
    scene_.objects.push_back(std::move(object));
}

// NFF's negative radii mean "seen from inside only"; SFF objects are two-sided.
double NffReader::Radius(const std::string& what, FileLoc* loc) {
    const double written = Number(what, loc);
    if (written < 0.0)
        Warn(*loc, "negative radius " + FormatNumber(written) +
                       ": NFF's inside-only objects are two-sided here, as in SFF");
    return std::fabs(written);
}

void NffReader::ReadSphere(const FileLoc& loc) {
    BeginRecord("sphere (s)", 4);
    SphereShape s;
    s.center = Vector("OBJECT (SPHERE) CENTER", -kCoordMax, kCoordMax);
    FileLoc radiusLoc;
    s.radius = Radius("OBJECT (SPHERE) Radius", &radiusLoc);
    CheckRange(radiusLoc, "OBJECT (SPHERE) Radius", s.radius, kRoundoff, kSizeMax);
    AddObject(ObjectKind::Sphere, loc, s);
}

void NffReader::ReadCone(const FileLoc& loc) {
    BeginRecord("cone (c)", 8);
    ConeShape c;
    FileLoc radiusLoc;
    c.base = Vector("OBJECT (CONE) BASE", -kCoordMax, kCoordMax);
    c.baseRadius = Radius("OBJECT (CONE) BASE Radius", &radiusLoc);
    c.apex = Vector("OBJECT (CONE) APEX", -kCoordMax, kCoordMax);
    c.apexRadius = Radius("OBJECT (CONE) APEX Radius", &radiusLoc);
    // SFF wants the wider end first; the open surface is the same either way. A true cone gets
    // the smallest apex radius SFF accepts.
    if (c.apexRadius > c.baseRadius) {
        std::swap(c.base, c.apex);
        std::swap(c.baseRadius, c.apexRadius);
    }
    c.apexRadius = std::max(c.apexRadius, kRoundoff);
    CheckRange(loc, "OBJECT (CONE) BASE Radius", c.baseRadius, kRoundoff, kSizeMax);
    if (glm::length(c.apex - c.base) < kRoundoff)
        throw InputError(loc, "bad OBJECT (CONE) APEX and BASE: they are the same point");
    AddObject(ObjectKind::Cone, loc, c);
}

void NffReader::ReadPolygon(const FileLoc& loc) {
    BeginRecord("polygon (p)", 1);
    const int count = Count("polygon (p) vertex count", 3);
    record_.numbers = 1 + 3LL * count;
    PolygonBlock block;
    for (int i = 0; i < count; ++i)
        block.vertices.push_back(Vector("OBJECT (POLYGON) VERTEX", -kCoordMax, kCoordMax));
    // Drop a vertex that repeats the next one, cyclically, as the SPD library does before
    // writing either file.
    std::vector<Vec3>& v = block.vertices;
    for (size_t i = 0; i < v.size();) {
        if (glm::length(v[i] - v[(i + 1) % v.size()]) < kSameVertex)
            v.erase(v.begin() + static_cast<long>(i));
        else
            ++i;
    }
    if (v.size() < 3) {
        Warn(loc, "polygon (p) skipped: it has fewer than 3 distinct vertices");
        return;
    }
    block.polygons.emplace_back(v.size());
    std::iota(block.polygons[0].begin(), block.polygons[0].end(), 0);
    block.polygonLocs.push_back(loc);
    AddObject(ObjectKind::Polygon, loc, std::move(block));
}

// One SFF triangle object per triangle, as the writer does. The SPD splits its patches into
// triangles itself; a larger one read here is split as a fan around its first vertex.
void NffReader::ReadPatch(const FileLoc& loc) {
    BeginRecord("polygonal patch (pp)", 1);
    const int count = Count("polygonal patch (pp) vertex count", 3);
    record_.numbers = 1 + 6LL * count;
    std::vector<Vec3> position, normal;  // not reserved: the count may be absurd
    for (int i = 0; i < count; ++i) {
        position.push_back(Vector("OBJECT (TRIANGLE) VERTEX Coord", -kCoordMax, kCoordMax));
        const FileLoc normalLoc = Loc();
        normal.push_back(Vector("OBJECT (TRIANGLE) VERTEX Normal", -kCoordMax, kCoordMax));
        if (glm::length(normal.back()) < kRoundoff)
            throw InputError(normalLoc, "no OBJECT (TRIANGLE) VERTEX Normal: vertex " +
                                            std::to_string(i + 1) + " has a zero normal");
    }
    for (int k = 1; k + 1 < count; ++k) {
        TriangleRecord t;
        t.loc = loc;
        const int corner[3] = {0, k, k + 1};
        for (int i = 0; i < 3; ++i) {
            t.position[i] = position[corner[i]];
            t.normal[i] = normal[corner[i]];
        }
        TriangleBlock block;
        block.triangles.push_back(t);
        AddObject(ObjectKind::Triangle, loc, std::move(block));
    }
}

}  // namespace

Scene ReadNffText(const std::string& name, std::string text, Warnings* warnings) {
    NffReader reader(name, std::move(text), warnings);
    return reader.Read();
}

Scene ReadNffFile(const std::string& path, Warnings* warnings) {
    SceneSource in = ReadSceneSource(path, "scene");
    return ReadNffText(in.name, std::move(in.text), warnings);
}

bool LooksLikeNff(const std::string& text) {
    size_t pos = 0;
    int line = 1;
    Token first, second;
    if (!NextToken(text, pos, line, &first) || !NextToken(text, pos, line, &second)) return false;
    if (first.text == "v") return second.text == "from";
    const std::string_view entities[] = {"b", "l", "f", "c", "s", "p", "pp"};
    return std::find(std::begin(entities), std::end(entities), first.text) != std::end(entities) &&
           ParseNumber(second.text).has_value();
}

}  // namespace sfft
