// SCN is read by translating it, the way scn2sff 1.6.4 does (scn.md), into SFF text in memory
// and handing that to the SFF reader, so both paths build the same Scene by construction. Every
// SFF line remembers the SCN line it came from, and locations are mapped back afterwards.
#include "scn/scn_reader.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <iterator>
#include <map>
#include <optional>

#include "scene/sff_schema.h"
#include "scn/scn_colors.h"
#include "scn/scn_preprocess.h"
#include "sff/reader.h"
#include "util/roundoff.h"
#include "util/text_file.h"

namespace sfft {

namespace {

constexpr int kMaxStack = 64;
constexpr int kMaxLevels = 32;
constexpr int kMaxDepth = 1000;
// Facets of all the tori of one scene together, which bounds the memory a short file can ask
// for (each facet costs a few kilobytes on its way through SFF text). Fuzzing builds take
// fewer, so that every input stays quick under the sanitizers.
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
constexpr int kMaxTorusFacets = 2000;
#else
constexpr int kMaxTorusFacets = 1000000;
#endif

using Mat = std::array<double, 16>;  // row-major, column vectors

enum class Tok { End, Real, Int, Word, File, Char };

struct Token {
    Tok type = Tok::End;
    std::string text;  // keywords in their canonical spelling
    bool keyword = false;
    int line = 1, col = 1;
};

const std::map<std::string, std::string>& Keywords() {
    static const std::map<std::string, std::string> table = [] {
        std::map<std::string, std::string> t;
        const char* synonyms[][2] = {{"from", "eye"},
                                     {"at", "look"},
                                     {"to", "look"},
                                     {"fov", "angle"},
                                     {"back", "background"},
                                     {"ior", "refraction"},
                                     {"dir", "directional"},
                                     {"ext", "extended"},
                                     {"metallic", "metal"},
                                     {"die", "dielectric"},
                                     {"trunc", "truncated"},
                                     {"begin", "group"},
                                     {"end", "ungroup"},
                                     {"bicubicpatch", "patch"},
                                     {"bicubic_patch", "patch"},
                                     {"reset", "none"},
                                     {"invariant", "local"},
                                     {"checkers", "checker"},
                                     {"fbm_bump", "fbmbump"},
                                     {"image_map", "imagemap"},
                                     {"mapimage", "imagemap"},
                                     {"map_image", "imagemap"},
                                     {"difference", "subtraction"}};
        for (auto& s : synonyms) t[s[0]] = s[1];
        const char* words[] = {
            "eye",         "look",        "up",          "angle",       "background", "ambient",
            "refraction",  "light",       "point",       "directional", "spot",       "extended",
            "linear",      "planar",      "surface",     "strauss",     "mono",       "matte",
            "plastic",     "metal",       "dielectric",  "glass",       "emitter",    "noshadow",
            "open",        "truncated",   "file",        "normal",      "data",       "group",
            "ungroup",     "next",        "sphere",      "cube",        "box",        "cone",
            "cylinder",    "wedge",       "tetra",       "prism",       "pyramid",    "disc",
            "ring",        "patch",       "polygon",     "triangle",    "quadrangle", "torus",
            "text3d",      "csg",         "list",        "transform",   "none",       "scale",
            "translate",   "rotate",      "general",     "texture",     "local",      "checker",
            "blotch",      "bump",        "marble",      "fbm",         "fbmbump",    "wood",
            "round",       "bozo",        "ripples",     "waves",       "spotted",    "dents",
            "agate",       "wrinkles",    "granite",     "gradient",    "imagemap",   "gloss",
            "bump3",       "int",         "sin",         "cos",         "tan",        "asin",
            "acos",        "atan",        "sqrt",        "rtod",        "dtor",       "exp",
            "log",         "abs",         "max",         "min",         "dotvector",  "addvector",
            "diffvector",  "scalevector", "crossvector", "normvector",  "union",      "subtraction",
            "intersection"};
        for (const char* w : words) t[w] = w;
        return t;
    }();
    return table;
}

// A texture's keyword is its SFF name (the null texture has none).
std::optional<TextureType> TextureKind(const Token& t) {
    if (!t.keyword) return std::nullopt;
    const std::optional<TextureType> type = sff::TextureTypeNamed(t.text);
    if (type == TextureType::Null) return std::nullopt;
    return type;
}

bool IsWord(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
}
bool IsDigit(char c) {
    return std::isdigit(static_cast<unsigned char>(c)) != 0;
}

class Lexer {
  public:
    Lexer(std::string name, std::string text) : name_(std::move(name)), text_(std::move(text)) {}

    Token Next() {
        SkipBlanks();
        Token t;
        t.line = line_;
        t.col = col_;
        if (pos_ >= text_.size()) return t;
        const size_t num = NumberLength(), ident = IdentLength(), file = FileLength();
        // Longest match; on a tie a keyword or name beats a number, which beats a file name.
        if (ident >= 2 && ident >= num && ident >= file) {
            t.type = Tok::Word;
            t.text = text_.substr(pos_, ident);
            const auto it = Keywords().find(t.text);
            if (it != Keywords().end()) {
                t.text = it->second;
                t.keyword = true;
            }
            Advance(ident);
        } else if (num > 0 && num >= file && num >= ident) {
            t.text = text_.substr(pos_, num);
            t.type =
                t.text.find_first_not_of("0123456789") == std::string::npos ? Tok::Int : Tok::Real;
            Advance(num);
        } else if (file > 0 && file >= ident) {
            t.type = Tok::File;
            t.text = text_.substr(pos_, file);
            Advance(file);
        } else {
            t.type = Tok::Char;
            t.text = text_.substr(pos_, 1);
            Advance(1);
        }
        return t;
    }

  private:
    void Advance(size_t n) {
        for (size_t i = 0; i < n; ++i) {
            if (text_[pos_ + i] == '\n') {
                ++line_;
                col_ = 1;
            } else {
                ++col_;
            }
        }
        pos_ += n;
    }

    void SkipBlanks() {
        while (pos_ < text_.size()) {
            const char c = text_[pos_];
            if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
                Advance(1);
            } else if (c == '%' || c == ';' || c == '#') {
                size_t end = text_.find('\n', pos_);
                if (end == std::string::npos) end = text_.size();
                Advance(end - pos_);
            } else {
                break;
            }
        }
    }

    size_t Digits(size_t p) const {
        size_t q = p;
        while (q < text_.size() && IsDigit(text_[q])) ++q;
        return q - p;
    }

    size_t NumberLength() const {
        size_t p = pos_;
        const size_t whole = Digits(p);
        p += whole;
        bool fraction = false;
        if (p < text_.size() && text_[p] == '.' && Digits(p + 1) > 0) {
            p += 1 + Digits(p + 1);
            fraction = true;
        }
        if (!whole && !fraction) return 0;
        if (p < text_.size() && std::strchr("DdEe", text_[p])) {
            size_t q = p + 1;
            if (q < text_.size() && (text_[q] == '+' || text_[q] == '-')) ++q;
            if (Digits(q) > 0) p = q + Digits(q);
        }
        return p - pos_;
    }

    size_t IdentLength() const {
        if (!std::isalpha(static_cast<unsigned char>(text_[pos_]))) return 0;
        size_t p = pos_ + 1;
        while (p < text_.size() && IsWord(text_[p])) ++p;
        return p - pos_;
    }

    // [./~]* word+ [word./]* ending in "." word+ (scn.md §2).
    size_t FileLength() {
        size_t p = pos_;
        while (p < text_.size() && std::strchr("./~", text_[p])) ++p;
        const size_t first = p;
        if (p >= text_.size() || !IsWord(text_[p])) return 0;
        // Every token inside one run of [word./] characters ends its file name at the same
        // place, so the run is scanned once, not once per token ("a/b/c/..." stays linear).
        if (first < fileRun_.start || first >= fileRun_.end) fileRun_ = ScanFileRun(first);
        // The longest name ends where the last run of word characters preceded by a '.' ends.
        if (fileRun_.dotWordStart > first) return fileRun_.dotWordEnd - pos_;
        return 0;
    }

    struct FileRun {
        size_t start = 0, end = 0;                // [word./]* from a word character
        size_t dotWordStart = 0, dotWordEnd = 0;  // its last ".word+", if any (start 0: none)
    };

    FileRun ScanFileRun(size_t first) const {
        FileRun run;
        run.start = first;
        size_t p = first;
        while (p < text_.size() && (IsWord(text_[p]) || text_[p] == '.' || text_[p] == '/')) ++p;
        run.end = p;
        size_t end = p;
        while (end > first + 1) {
            if (!IsWord(text_[end - 1])) {
                --end;
                continue;
            }
            size_t q = end;
            while (q > first && IsWord(text_[q - 1])) --q;
            if (q > first && text_[q - 1] == '.') {
                run.dotWordStart = q;
                run.dotWordEnd = end;
                break;
            }
            end = q;
        }
        return run;
    }

    std::string name_, text_;
    size_t pos_ = 0;
    FileRun fileRun_;
    int line_ = 1, col_ = 1;
};

std::string Fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.15g", v == 0.0 ? 0.0 : v);
    return buf;
}

std::string FmtG(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v == 0.0 ? 0.0 : v);
    return buf;
}

std::string Join(const std::vector<double>& v, std::string (*fmt)(double) = Fmt) {
    std::string s;
    for (double x : v) {
        if (!s.empty()) s += ' ';
        s += fmt(x);
    }
    return s;
}

// A record's number in the SFF text.
template <typename Kind>
std::string Id(Kind kind) {
    return std::to_string(static_cast<int>(kind));
}

std::string Str(const Vec3& v) {
    return Fmt(v.x) + " " + Fmt(v.y) + " " + Fmt(v.z);
}

Mat Identity() {
    return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
}

// Nested parentheses and powers recurse; the depth is bounded as bison's stack would be.
class DepthGuard {
  public:
    explicit DepthGuard(int& depth) : depth_(++depth) {}
    ~DepthGuard() { --depth_; }

  private:
    int& depth_;
};

// One SFF line with the SCN line it comes from.
struct Line {
    std::string text;
    int scnLine;
};

enum class ScopeKind { Top, Group, Local, Tree };

struct Scope {
    ScopeKind kind = ScopeKind::Top;
    int surface = 0;  // 1-based; 0 = none yet
    double refraction = 1.0;
    std::vector<Mat> transforms;
    std::vector<std::string> textures;  // whole "64 ..." lines
    bool hasObject = false, endsWithAttribute = false;
};

struct Tree {
    bool isList = false, next = false;
    size_t depth = 0;  // scopes_.size() once the tree's scopes are pushed
};

class ScnParser {
  public:
    ScnParser(const ScnSourceMap& map, const std::string& name, std::string text)
        : map_(map), lex_(name, std::move(text)) {
        tok_ = lex_.Next();
        scopes_.emplace_back();
    }

    std::string Translate(std::vector<int>* lineMap);

  private:
    // Tokens.
    [[noreturn]] void Fail(const Token& t, const std::string& msg) const {
        throw InputError(map_.At(t.line), "col " + std::to_string(t.col) + ": " + msg);
    }
    [[noreturn]] void Fail(const std::string& msg) const { Fail(tok_, msg); }
    [[noreturn]] void ParseError() const {
        Fail(tok_.type == Tok::End ? "parse error at end of input"
                                   : "parse error at \"" + Excerpt(tok_.text) + "\"");
    }
    [[noreturn]] void Unsupported(const Token& at, const std::string& what) const {
        Fail(at, "not supported yet: " + what);
    }
    Token Take() {
        Token t = tok_;
        tok_ = lex_.Next();
        return t;
    }
    bool IsKey(const char* k) const { return tok_.keyword && tok_.text == k; }
    bool IsChar(char c) const { return tok_.type == Tok::Char && tok_.text[0] == c; }
    bool AcceptKey(const char* k) {
        if (!IsKey(k)) return false;
        Take();
        return true;
    }
    // An object's modifier word, given before its local attributes or here.
    bool Modifier(const char* k) {
        for (auto it = modifiers_.begin(); it != modifiers_.end(); ++it)
            if (*it == k) {
                modifiers_.erase(it);
                return true;
            }
        return AcceptKey(k);
    }
    void ExpectKey(const char* k) {
        if (!AcceptKey(k)) ParseError();
    }
    void ExpectChar(char c) {
        if (!IsChar(c)) ParseError();
        Take();
    }

    // Numbers (scn.md §3).
    bool IsRealStart() const;
    double Real();
    double Expr();
    double Term();
    double Power();
    double Function();
    double Checked(double lo, double hi, const char* msg);
    double Positive() { return Checked(0.0, HUGE_VAL, "negative REAL"); }
    double Unit() { return Checked(0.0, 1.0, "REAL outside [0,1]"); }
    double Angle90() { return Checked(0.0, 90.0, "REAL outside [0,90] (degrees)"); }
    int Integer();
    Vec3 Point(bool vectorForms);
    Vec3 Vector();
    bool IsColorStart() const;
    Vec3 Color(bool extended);

    // Statements.
    void Statement();
    bool Attribute();
    void View();
    void LightStatement();
    int SurfaceForm(bool textureSurface);
    int AddSurface(const std::string& text, int line);
    void TransformStatement();
    std::optional<Mat> Transformation(bool texture);
    void TextureStatement();
    void Object();
    void ObjectData(const std::string& kind, const Token& at);
    void CsgBegin(bool isList, int op, const Token& at);
    void CsgNext(const Token& at);
    void CsgEnd(bool isList, const Token& at);
    void PushScope(ScopeKind kind);
    void PopScope();

    // Output.
    int CurrentSurface(int line);
    // "id S R": the record's start with the current (or given) surface and refraction.
    std::string Head(ObjectKind kind, int line) { return HeadWith(kind, CurrentSurface(line)); }
    std::string HeadWith(ObjectKind kind, int surface) {
        return Id(kind) + " " + std::to_string(surface) + " " + Fmt(scopes_.back().refraction);
    }
    void Emit(const std::string& text, int line) { objects_.push_back({text, line}); }
    void Record(const std::string& text, int line) {
        Emit(text, line);
        ++records_;
    }
    void EmitAttributes(int line);
    void Disc(const Vec3& c, const Vec3& n, double r, int line);
    void PolygonBlock(const std::vector<std::vector<int>>& faces, const std::vector<Vec3>& verts,
                      int line);
    bool InCsgOutsideLists() const;
    bool WrapClosed(int line);
    void UnwrapClosed(bool wrapped, int line);
    void PrismOrPyramid(bool pyramid, const Token& at);
    void Torus(const Token& at);
    size_t TreeBase() const;
    std::string DataFile(ObjectKind kind, int surface);

    const ScnSourceMap& map_;
    Lexer lex_;
    Token tok_;
    std::vector<Scope> scopes_;
    std::vector<Tree> trees_;
    std::vector<std::string> modifiers_;
    bool dielectric_ = false;
    double torusFacets_ = 0.0;  // so far, over every torus
    int depth_ =
        0;  // of Real() calls, to bound the recursion  // the last surface form set the refraction
    int levels_ = 0;  // groups and local attribute lists, for the view/light rule

    std::optional<Vec3> eye_, look_, up_, angles_, background_, ambient_;
    int viewLine_ = 1;
    std::vector<Line> lights_, surfaces_, objects_;
    std::vector<std::string> surfaceKeys_;
    int records_ = 0;
};

// ---- numbers ----

bool ScnParser::IsRealStart() const {
    if (tok_.type == Tok::Real || tok_.type == Tok::Int) return true;
    if (tok_.type == Tok::Char) return std::strchr("-+(", tok_.text[0]) != nullptr;
    static const char* fns[] = {"int",  "sin",  "cos", "tan", "asin", "acos", "atan", "sqrt",
                                "rtod", "dtor", "exp", "log", "abs",  "max",  "min",  "dotvector"};
    if (tok_.keyword)
        for (const char* f : fns)
            if (tok_.text == f) return true;
    return false;
}

double ScnParser::Real() {
    const DepthGuard guard(depth_);
    if (depth_ > kMaxDepth) Fail("parser stack overflow");
    if (IsChar('-') || IsChar('+')) {
        // A sign applies to a literal or a parenthesised expression only.
        const bool negative = Take().text[0] == '-';
        if (!(tok_.type == Tok::Real || tok_.type == Tok::Int || IsChar('('))) ParseError();
        const double v = Real();
        return negative ? -v : v;
    }
    if (tok_.type == Tok::Real || tok_.type == Tok::Int) {
        std::string s = Take().text;
        for (char& c : s)
            if (c == 'd' || c == 'D') c = 'e';
        return std::strtod(s.c_str(), nullptr);
    }
    if (IsChar('(')) {
        Take();
        const double v = Expr();
        ExpectChar(')');
        return v;
    }
    if (tok_.keyword && IsRealStart()) return Function();
    ParseError();
}

double ScnParser::Expr() {
    double v = Term();
    while (IsChar('+') || IsChar('-')) {
        const bool minus = Take().text[0] == '-';
        const double r = Term();
        v = minus ? v - r : v + r;
    }
    return v;
}

double ScnParser::Term() {
    double v = Power();
    while (IsChar('*') || IsChar('/') || IsChar('|')) {
        const Token op = Take();
        const double r = Power();
        if (op.text[0] == '*') {
            v *= r;
        } else if (op.text[0] == '/') {
            if (std::fabs(r) < kRoundoff) Fail(op, "division by ZERO");
            v /= r;
        } else {
            // Both sides rounded to integers; beyond 2^62 (or NaN) no integer holds them.
            constexpr double kIntegerRange = 4.6e18;
            const double ra = std::floor(v + 0.5), rb = std::floor(r + 0.5);
            if (!(std::fabs(ra) < kIntegerRange && std::fabs(rb) < kIntegerRange))
                Fail(op, "remainder operand out of the integer range");
            const long long a = static_cast<long long>(ra);
            const long long b = static_cast<long long>(rb);
            if (b == 0) Fail(op, "remainder base is ZERO");
            v = static_cast<double>(a % b);
        }
    }
    return v;
}

double ScnParser::Power() {
    const DepthGuard guard(depth_);
    if (depth_ > kMaxDepth) Fail("parser stack overflow");
    const double base = Real();
    if (!IsChar('^')) return base;
    const Token op = Take();
    const double e = Power();
    if (std::fabs(base) < kRoundoff) Fail(op, "power base is ZERO");
    if (e == 0.0) return 1.0;
    if (e == 1.0) return base;
    if (e == -1.0) return 1.0 / base;
    return std::pow(base, e);
}

double ScnParser::Function() {
    const Token f = Take();
    ExpectChar('(');
    const std::string& n = f.text;
    double v;
    if (n == "max" || n == "min") {
        const double a = Expr();
        ExpectChar(',');
        const double b = Expr();
        v = n == "max" ? std::max(a, b) : std::min(a, b);
    } else if (n == "dotvector") {
        const Vec3 a = Point(true);
        ExpectChar(',');
        const Vec3 b = Point(true);
        v = glm::dot(a, b);
    } else {
        const double x = Expr();
        if (n == "int") {
            if (std::fabs(x) > 2147483647.0) Fail(f, "cannot convert REAL to INTEGER");
            v = std::trunc(x);
        } else if (n == "sin") {
            v = std::sin(x);
        } else if (n == "cos") {
            v = std::cos(x);
        } else if (n == "tan") {
            v = std::tan(x);
        } else if (n == "asin" || n == "acos") {
            if (std::fabs(x) > 1.0 + kRoundoff)
                Fail(f, n == "asin" ? "invalid ASIN ARGUMENT" : "invalid ACOS ARGUMENT");
            const double c = std::max(-1.0, std::min(1.0, x));
            v = n == "asin" ? std::asin(c) : std::acos(c);
        } else if (n == "atan") {
            v = std::atan(x);
        } else if (n == "sqrt") {
            if (std::fabs(x) < kRoundoff)
                v = 0.0;
            else if (x < 0.0)
                Fail(f, "invalid SQRT ARGUMENT");
            else
                v = std::sqrt(x);
        } else if (n == "rtod") {
            v = x / M_PI * 180.0;
        } else if (n == "dtor") {
            v = x / 180.0 * M_PI;
        } else if (n == "exp") {
            v = std::exp(x);
        } else if (n == "log") {
            if (x < kRoundoff) Fail(f, "invalid LOG ARGUMENT");
            v = std::log(x);
        } else {
            v = std::fabs(x);
        }
    }
    ExpectChar(')');
    return v;
}

double ScnParser::Checked(double lo, double hi, const char* msg) {
    const Token at = tok_;
    const double v = Real();
    if (v < lo || v > hi) Fail(at, msg);
    return v;
}

int ScnParser::Integer() {
    const Token at = tok_;
    bool negative = false;
    if (IsChar('-') || IsChar('+')) negative = Take().text[0] == '-';
    double v;
    if (tok_.type == Tok::Int) {
        v = std::strtod(Take().text.c_str(), nullptr);
    } else if (IsKey("int")) {
        v = Function();
    } else {
        ParseError();
    }
    if (std::fabs(v) > 2147483647.0) Fail(at, "cannot convert REAL to INTEGER");
    return static_cast<int>(negative ? -v : v);
}

Vec3 ScnParser::Point(bool vectorForms) {
    const Token at = tok_;
    auto binary = [&](auto second) {
        Take();
        ExpectChar('(');
        const Vec3 a = Point(true);
        ExpectChar(',');
        const Vec3 r = second(a);
        ExpectChar(')');
        return r;
    };
    if (IsKey("addvector")) return binary([&](const Vec3& a) { return a + Point(true); });
    if (IsKey("diffvector")) return binary([&](const Vec3& a) { return a - Point(true); });
    if (IsKey("scalevector"))
        return binary([&](const Vec3& a) {
            // A real scales uniformly, three reals component-wise.
            const double x = Real();
            if (IsChar(')')) return a * x;
            const double y = Real();
            return a * Vec3(x, y, Real());
        });
    if (IsKey("crossvector") || IsKey("normvector")) {
        if (!vectorForms) ParseError();
        const bool cross = IsKey("crossvector");
        Take();
        ExpectChar('(');
        Vec3 v = Vector();
        if (cross) {
            ExpectChar(',');
            v = glm::cross(v, Vector());
        } else if (glm::length(v) < kRoundoff) {
            Fail(at, "cannot normalize a NULL VECTOR");
        } else {
            v = glm::normalize(v);
        }
        ExpectChar(')');
        return v;
    }
    Vec3 p;
    p.x = Real();
    p.y = Real();
    p.z = Real();
    return p;
}

Vec3 ScnParser::Vector() {
    const Token at = tok_;
    const Vec3 v = Point(true);
    if (std::fabs(v.x) < kRoundoff && std::fabs(v.y) < kRoundoff && std::fabs(v.z) < kRoundoff)
        Fail(at, "null VECTOR");
    return v;
}

bool ScnParser::IsColorStart() const {
    return IsRealStart() || IsKey("mono") || (tok_.type == Tok::Word && !tok_.keyword);
}

Vec3 ScnParser::Color(bool extended) {
    const Token at = tok_;
    Vec3 c;
    if (AcceptKey("mono")) {
        c = Vec3(extended ? Real() : Unit());
    } else if (tok_.type == Tok::Word && !tok_.keyword) {
        const std::string n = Take().text;
        for (const ScnColor& e : ScnColorTable())
            if (n == e.name) return e.value;
        Fail(at, "cannot find COLOR \"" + Excerpt(n) + "\"");
    } else {
        for (int i = 0; i < 3; ++i) c[i] = extended ? Real() : Unit();
    }
    return c;
}

// ---- statements ----

std::string ScnParser::Translate(std::vector<int>* lineMap) {
    if (tok_.type == Tok::End) Fail("no statements");
    while (tok_.type != Tok::End) Statement();
    if (!trees_.empty()) Fail(trees_.back().isList ? "incomplete LIST" : "incomplete CSG tree");
    if (records_ == 0) Fail("no objects");

    std::vector<Line> out;
    auto add = [&](const std::string& s, int line) { out.push_back({s, line}); };
    const int v = viewLine_;
    add("+L" + std::to_string(lights_.size()) + " +S" + std::to_string(surfaces_.size()) + " +O" +
            std::to_string(records_) + " - view",
        v);
    add(Str(eye_.value_or(Vec3(5, 0, 0))), v);
    add(Str(look_.value_or(Vec3(0))), v);
    add(Str(up_.value_or(Vec3(0, 1, 0))), v);
    const Vec3 a = angles_.value_or(Vec3(22.5, 22.5, 0));
    add(Fmt(a.x) + " " + Fmt(a.y), v);
    add("colors", v);
    add(Str(background_.value_or(Vec3(0.2, 0.5, 0.7))), v);
    add(Str(ambient_.value_or(Vec3(0.1))), v);
    add("lights", v);
    out.insert(out.end(), lights_.begin(), lights_.end());
    add("", v);
    add("surfaces", v);
    out.insert(out.end(), surfaces_.begin(), surfaces_.end());
    add("", v);
    add("objects", v);
    out.insert(out.end(), objects_.begin(), objects_.end());
    const int last = objects_.empty() ? v : objects_.back().scnLine;
    add("", last);
    add("end", last);

    std::string text;
    lineMap->assign(1, v);
    for (const Line& l : out) {
        text += l.text + "\n";
        lineMap->push_back(l.scnLine);
    }
    return text;
}

void ScnParser::Statement() {
    if (tok_.keyword) {
        const std::string& k = tok_.text;
        if (k == "eye" || k == "look" || k == "up" || k == "angle" || k == "background" ||
            k == "ambient") {
            if (levels_ > 0) ParseError();
            return View();
        }
        if (k == "light") {
            if (levels_ > 0) ParseError();
            return LightStatement();
        }
        if (Attribute()) {
            scopes_.back().endsWithAttribute = true;
            return;
        }
        if (k == "group") {
            Take();
            if (++levels_ > kMaxLevels) Fail("too many GROUP LEVELS");
            PushScope(ScopeKind::Group);
            while (!IsKey("ungroup")) {
                if (tok_.type == Tok::End) ParseError();
                Statement();
            }
            if (scopes_.back().kind != ScopeKind::Group)
                Unsupported(tok_, "a CSG tree or list that ends outside its group");
            if (!scopes_.back().hasObject || scopes_.back().endsWithAttribute) ParseError();
            Take();
            PopScope();
            --levels_;
            scopes_.back().hasObject = true;
            scopes_.back().endsWithAttribute = false;
            return;
        }
    }
    Object();
    scopes_.back().hasObject = true;
    scopes_.back().endsWithAttribute = false;
}

// surface, transform, refraction and texture; false when the token starts none of them.
bool ScnParser::Attribute() {
    if (IsKey("surface")) {
        Take();
        const int s = SurfaceForm(false);
        scopes_.back().surface = s;
    } else if (IsKey("refraction")) {
        Take();
        const Token at = tok_;
        const double r = Real();
        if (r < 1.0) Fail(at, "REFRACTION index smaller than 1");
        scopes_.back().refraction = r;
    } else if (IsKey("transform")) {
        TransformStatement();
    } else if (IsKey("texture") || TextureKind(tok_)) {
        TextureStatement();
    } else {
        return false;
    }
    return true;
}

void ScnParser::View() {
    const Token at = Take();
    const std::string& k = at.text;
    auto once = [&](std::optional<Vec3>& slot, const char* what, const Vec3& value) {
        if (slot) Fail(at, std::string(what) + " already defined");
        slot = value;
    };
    if (viewLine_ == 1) viewLine_ = at.line;
    if (k == "eye") {
        once(eye_, "FROM POINT", Point(false));
    } else if (k == "look") {
        once(look_, "AT POINT", Point(false));
    } else if (k == "up") {
        once(up_, "UP VECTOR", Vector());
    } else if (k == "angle") {
        const double h = Angle90();
        const double v = IsRealStart() ? Angle90() : h;
        once(angles_, "VIEW ANGLES", Vec3(h, v, 0));
    } else if (k == "background") {
        once(background_, "BACKGROUND COLOR", Color(false));
    } else {
        once(ambient_, "AMBIENT COLOR", Color(false));
    }
}

void ScnParser::LightStatement() {
    const Token at = Take();
    std::string s;
    if (AcceptKey("point")) {
        const Vec3 p = Point(false);
        const Vec3 c = IsColorStart() ? Color(true) : Vec3(1.0);
        s = Id(LightType::Point) + " " + Str(p) + " " + Str(c);
    } else if (AcceptKey("directional")) {
        const Vec3 v = Vector();
        const Vec3 c = IsColorStart() ? Color(false) : Vec3(1.0);
        // scn2sff: a point light far away opposite the direction, negated = unattenuated.
        s = Id(LightType::Point) + " " + Str(-glm::normalize(v) * 100000.0) + " " + Str(-c);
    } else if (AcceptKey("spot")) {
        const Vec3 p = Point(false);
        const Vec3 v = Vector();
        const Vec3 c = Color(true);
        double angle = 45.0, factor = 1.0;
        if (IsRealStart()) {
            angle = Angle90();
            if (IsRealStart()) factor = Positive();
        }
        s = Id(LightType::Spot) + " " + Str(p) + " " + Str(c) + " " + Str(v) + " " + Fmt(angle) +
            " " + Fmt(factor);
    } else if (AcceptKey("extended")) {
        const Vec3 p = Point(false);
        const Vec3 c = Color(true);
        const double r = Positive();
        const int n = Integer();
        s = Id(LightType::Extended) + " " + Str(p) + " " + Str(c) + " " + Fmt(r) + " " +
            std::to_string(n);
    } else if (AcceptKey("linear")) {
        const Vec3 p = Point(false);
        const Vec3 c = Color(true);
        const Vec3 v = Vector();
        const int n = Integer();
        s = Id(LightType::Planar) + " " + Str(p) + " " + Str(c) + " " + Str(v) + " 0 0 0 " +
            std::to_string(n) + " 0";
    } else if (AcceptKey("planar")) {
        const Vec3 p = Point(false);
        const Vec3 c = Color(true);
        const Vec3 v1 = Vector();
        const Vec3 v2 = Vector();
        const int n1 = Integer();
        const int n2 = Integer();
        s = Id(LightType::Planar) + " " + Str(p) + " " + Str(c) + " " + Str(v1) + " " + Str(v2) +
            " " + std::to_string(n1) + " " + std::to_string(n2);
    } else {
        ParseError();
    }
    lights_.push_back({s, at.line});
}

// Surfaces are shared when their scn2sff text (%g) is identical; the index is 1-based.
int ScnParser::AddSurface(const std::string& numbers, int line) {
    std::vector<double> v;
    const char* p = numbers.c_str();
    char* end;
    for (double x = std::strtod(p, &end); end != p; x = std::strtod(p, &end)) {
        v.push_back(x);
        p = end;
    }
    const std::string key = Join(v, FmtG);
    for (size_t i = 0; i < surfaceKeys_.size(); ++i)
        if (surfaceKeys_[i] == key) return static_cast<int>(i) + 1;
    surfaceKeys_.push_back(key);
    surfaces_.push_back({numbers, line});
    return static_cast<int>(surfaces_.size());
}

int ScnParser::SurfaceForm(bool textureSurface) {
    const int line = tok_.line;
    bool emitter = false, noshadow = false;
    for (;;) {
        if (AcceptKey("emitter"))
            emitter = true;
        else if (AcceptKey("noshadow"))
            noshadow = true;
        else
            break;
    }
    // scn2sff forgets the flags of texture surfaces (scn.md §14.1); the reference has them off.
    if (textureSurface) emitter = noshadow = false;
    int type = 1;
    Vec3 c, kd, ks, kt(0.0);
    double n = 0.0, m = 0.0;
    if (AcceptKey("strauss")) {
        type = 2;
        c = Color(false);
        kd = Color(false);
        ks = Color(false);
        if (IsColorStart()) kt = Color(false);
    } else if (AcceptKey("matte")) {
        c = Color(false);
        kd = Vec3(0.999);
        ks = Vec3(0.0);
    } else if (IsKey("plastic") || IsKey("metal")) {
        const bool metal = Take().text == "metal";
        c = Color(false);
        const Vec3 k = Color(false);
        const double x = Unit();
        ks = metal ? Vec3(0.9) + 0.1 * k : 0.1 * k;
        kd = Vec3(1.0) - ks;
        n = 10.0 + 90.0 * x;
        m = metal ? 1.0 : 0.0;
    } else if (IsKey("dielectric") || IsKey("glass")) {
        if (textureSurface) ParseError();
        const bool glass = Take().text == "glass";
        c = Color(false);
        kt = Color(false);
        double eta = 1.52;
        if (!glass) {
            const Token at = tok_;
            eta = Real();
            if (eta < 1.0) Fail(at, "REFRACTION index smaller than 1");
        }
        kd = Vec3(0.0);
        ks = Vec3(1.0) - kt;
        n = 100.0;
        scopes_.back().refraction = eta;
        dielectric_ = true;
    } else {
        c = Color(false);
        if (IsColorStart()) {
            kd = Color(false);
            ks = Color(false);
            n = Positive();
            m = Unit();
            if (IsColorStart()) kt = Color(false);
        } else {
            kd = Vec3(0.9);
            ks = Vec3(0.1);
            n = 3.0;
            kt = Vec3(0.1);
        }
    }
    auto flag = [](double& x) { x = x <= 0.001 ? -0.001 : -x; };
    if (emitter) flag(c.r);
    if (noshadow) flag(c.g);
    std::string s = std::to_string(type) + " " + Str(c) + " " + Str(kd) + " " + Str(ks) + " ";
    s += type == 1 ? Fmt(n) + " " + Fmt(m) + " " + Str(kt) : Str(kt);
    return AddSurface(s, line);
}

int ScnParser::CurrentSurface(int line) {
    Scope& s = scopes_.back();
    if (s.surface == 0)
        s.surface = AddSurface("1 0.9 0.9 0.9 0.9 0.9 0.9 0.1 0.1 0.1 4 0 0 0 0", line);
    return s.surface;
}

std::optional<Mat> ScnParser::Transformation(bool texture) {
    const Token at = tok_;
    Mat m = Identity();
    if (AcceptKey("scale")) {
        Vec3 s(Real());
        if (IsRealStart()) {
            s.y = Real();
            s.z = Real();
        }
        if (std::fabs(s.x) < kRoundoff && std::fabs(s.y) < kRoundoff && std::fabs(s.z) < kRoundoff)
            Fail(at, texture ? "null TEXTURE SCALE" : "null SCALE");
        m[0] = s.x;
        m[5] = s.y;
        m[10] = s.z;
    } else if (AcceptKey("translate")) {
        const Vec3 p = Point(false);
        if (std::fabs(p.x) <= kRoundoff && std::fabs(p.y) <= kRoundoff &&
            std::fabs(p.z) <= kRoundoff)
            return std::nullopt;
        m[3] = p.x;
        m[7] = p.y;
        m[11] = p.z;
    } else if (AcceptKey("rotate")) {
        Vec3 axis;
        int fixed = -1;
        if (tok_.type == Tok::Char && (tok_.text == "x" || tok_.text == "y" || tok_.text == "z")) {
            fixed = Take().text[0] - 'x';
        } else {
            if (texture) Fail(at, "not supported yet: texture rotation about a vector");
            axis = glm::normalize(Vector());
        }
        const double a = Real();
        if (std::fabs(a) <= kRoundoff) return std::nullopt;
        const double c = std::cos(a * M_PI / 180.0), s = std::sin(a * M_PI / 180.0);
        if (fixed == 0) {
            m = {1, 0, 0, 0, 0, c, -s, 0, 0, s, c, 0, 0, 0, 0, 1};
        } else if (fixed == 1) {
            m = {c, 0, s, 0, 0, 1, 0, 0, -s, 0, c, 0, 0, 0, 0, 1};
        } else if (fixed == 2) {
            m = {c, -s, 0, 0, s, c, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
        } else {
            const double x = axis.x, y = axis.y, z = axis.z, t = 1.0 - c;
            m = {x * x + c * (1 - x * x),
                 x * y * t - z * s,
                 x * z * t + y * s,
                 0,
                 x * y * t + z * s,
                 y * y + c * (1 - y * y),
                 y * z * t - x * s,
                 0,
                 x * z * t - y * s,
                 y * z * t + x * s,
                 z * z + c * (1 - z * z),
                 0,
                 0,
                 0,
                 0,
                 1};
        }
    } else if (AcceptKey("general")) {
        for (int r = 0; r < 3; ++r) {
            const Vec3 p = Point(false);
            for (int k = 0; k < 3; ++k) m[4 * r + k] = p[k];
        }
        if (IsRealStart() || IsKey("addvector") || IsKey("diffvector") || IsKey("scalevector")) {
            const Vec3 p = Point(false);
            // scn2sff writes a texture's P4 in the bottom row (scn.md §14.5).
            for (int k = 0; k < 3; ++k) m[texture ? 12 + k : 4 * k + 3] = p[k];
        }
    } else {
        ParseError();
    }
    return m;
}

void ScnParser::TransformStatement() {
    Take();
    Scope& scope = scopes_.back();
    if (AcceptKey("none")) {
        scope.transforms.clear();
        return;
    }
    const std::optional<Mat> m = Transformation(false);
    if (!m) return;
    if (static_cast<int>(scope.transforms.size()) >= kMaxStack)
        Fail("maximum number of ENTITIES exceeded");
    scope.transforms.push_back(*m);
}

// "texture none|local|<transformation>", or a texture kind, with or without "texture" before.
void ScnParser::TextureStatement() {
    const Token at = tok_;
    const bool prefixed = AcceptKey("texture");
    auto matrixText = [](const std::optional<Mat>& m) {
        return m ? Join(std::vector<double>(m->begin(), m->end()))
                 : std::string(Join(std::vector<double>(16, 0.0)));
    };
    // A record 64 for scene object 0, the latest.
    auto record = [](TextureType type, const std::string& matrix) {
        return std::to_string(sff::kTextureRecord) + " " + Id(type) + " 0 " + matrix;
    };
    auto push = [&](const std::string& line) {
        Scope& scope = scopes_.back();
        if (static_cast<int>(scope.textures.size()) >= kMaxStack)
            Fail(at, "maximum number of ENTITIES exceeded");
        scope.textures.push_back(line);
    };
    if (prefixed && AcceptKey("none")) {
        scopes_.back().textures.clear();
        return;
    }
    if (prefixed && AcceptKey("local")) {
        // One null texture per stacked transformation, the last given first.
        std::vector<const Mat*> all;
        for (size_t i = TreeBase(); i < scopes_.size(); ++i)
            for (const Mat& m : scopes_[i].transforms) all.push_back(&m);
        for (auto it = all.rbegin(); it != all.rend(); ++it)
            push(record(TextureType::Null, matrixText(**it)));
        return;
    }
    if (prefixed && (IsKey("scale") || IsKey("translate") || IsKey("rotate") || IsKey("general"))) {
        const std::optional<Mat> m = Transformation(true);
        push(record(TextureType::Null, matrixText(m ? m : Identity())));
        return;
    }
    const std::optional<TextureType> type = TextureKind(tok_);
    if (!type) ParseError();
    Take();
    std::vector<std::string> p;
    auto num = [&](double v) { p.push_back(Fmt(v)); };
    auto map = [&]() { p.push_back(tok_.type == Tok::File ? Take().text : std::string("-")); };
    auto tsurface = [&]() {
        ExpectKey("surface");
        SurfaceForm(true);
        // scn2sff names the latest surface, not the shared one (scn.md §14.2).
        p.push_back(std::to_string(surfaces_.size()));
    };
    switch (*type) {
        case TextureType::Checker:
            tsurface();
            break;
        case TextureType::Blotch:
            num(Unit());
            tsurface();
            map();
            break;
        case TextureType::Bump:
        case TextureType::Round:
        case TextureType::Dents:
        case TextureType::Wrinkles:
        case TextureType::Gloss:
            num(Unit());
            break;
        case TextureType::Marble:
        case TextureType::Spotted:
        case TextureType::Agate:
        case TextureType::Granite:
            map();
            break;
        case TextureType::Fbm:
            num(Unit());
            num(Positive());
            num(Unit());
            num(Positive());
            num(Unit());
            p.push_back(std::to_string(Integer()));
            map();
            break;
        case TextureType::FbmBump: {
            const double offset = Unit(), scale = Positive();
            Positive();
            const int octaves = Integer();
            // scn2sff writes the scale twice and drops lambda (scn.md §14.3).
            num(offset);
            num(scale);
            num(scale);
            p.push_back(std::to_string(octaves));
            break;
        }
        case TextureType::Wood:
            if (IsColorStart()) {
                const Vec3 c = Color(false);
                for (int i = 0; i < 3; ++i) num(c[i]);
            } else {
                p.push_back("-1");
            }
            break;
        case TextureType::Bozo:
            num(Unit());
            map();
            break;
        case TextureType::Ripples:
            num(Positive());
            num(Real());
            num(Unit());
            break;
        case TextureType::Waves:
            num(Real());
            num(Real());
            num(Real());
            break;
        case TextureType::Gradient: {
            num(Unit());
            const Vec3 v = Vector();
            for (int i = 0; i < 3; ++i) num(v[i]);
            map();
            break;
        }
        case TextureType::ImageMap:
            num(Unit());
            p.push_back(std::to_string(Integer()));
            for (int i = 0; i < 2; ++i) {
                const Token axisAt = tok_;
                const int axis = Integer();
                if (axis < 1 || axis > 3) Fail(axisAt, "invalid U/V AXIS code for texture");
                p.push_back(std::to_string(axis));
            }
            if (tok_.type != Tok::File) ParseError();
            p.push_back(Take().text);
            break;
        case TextureType::Bump3:
            num(Unit());
            num(IsRealStart() ? Unit() : 0.001);
            break;
        case TextureType::Null:  // TextureKind gives no null texture
            break;
    }
    std::optional<Mat> m;
    if (IsKey("scale") || IsKey("translate") || IsKey("rotate") || IsKey("general"))
        m = Transformation(true);
    std::string line = record(*type, matrixText(m));
    for (const std::string& s : p) line += " " + s;
    push(line);
}

void ScnParser::PushScope(ScopeKind kind) {
    Scope s;
    s.kind = kind;
    s.surface = scopes_.back().surface;
    s.refraction = scopes_.back().refraction;
    scopes_.push_back(s);
}

void ScnParser::PopScope() {
    scopes_.pop_back();
}

// The scope from which an object's transformations and textures are gathered: everything
// inside the innermost open tree (what was in force before it went on its begin record).
size_t ScnParser::TreeBase() const {
    for (size_t i = scopes_.size(); i-- > 0;)
        if (scopes_[i].kind == ScopeKind::Tree) return i + 1;
    return 0;
}

void ScnParser::EmitAttributes(int line) {
    const size_t base = TreeBase();
    for (size_t i = scopes_.size(); i-- > base;)
        for (const Mat& m : scopes_[i].transforms)
            Emit(std::to_string(sff::kTransformationRecord) + " 0 " +
                     Join(std::vector<double>(m.begin(), m.end())),
                 line);
    for (size_t i = scopes_.size(); i-- > base;)
        for (const std::string& t : scopes_[i].textures) Emit(t, line);
}

// ---- objects ----

void ScnParser::Disc(const Vec3& c, const Vec3& n, double r, int line) {
    Record(Head(ObjectKind::Cone, line) + " " + Str(c) + " " + Fmt(r) + " " +
               Str(c + 0.001 * glm::normalize(n)) + " " + Fmt(1e-6 * r),
           line);
    EmitAttributes(line);
}

void ScnParser::PolygonBlock(const std::vector<std::vector<int>>& faces,
                             const std::vector<Vec3>& verts, int line) {
    Record(Head(ObjectKind::Polygon, line) + " 0 0 0 1 1 1 -", line);
    for (const auto& f : faces) {
        std::string s = std::to_string(f.size());
        for (int i : f) s += " " + std::to_string(i);
        Emit(s, line);
    }
    Emit("", line);
    for (const Vec3& v : verts) Emit(Str(v), line);
    Emit("", line);
    EmitAttributes(line);
}

// Closed objects inside a CSG tree become a list, so the tree sees one member.
bool ScnParser::InCsgOutsideLists() const {
    if (trees_.empty()) return false;
    for (const Tree& t : trees_)
        if (t.isList) return false;
    return true;
}

bool ScnParser::WrapClosed(int line) {
    if (!InCsgOutsideLists()) return false;
    CurrentSurface(line);
    Record(Id(ObjectKind::List) + " 0 0 0 - list begin 0", line);
    EmitAttributes(line);
    PushScope(ScopeKind::Tree);
    return true;
}

void ScnParser::UnwrapClosed(bool wrapped, int line) {
    if (!wrapped) return;
    PopScope();
    Record(Id(ObjectKind::List) + " 1 - list end 0        ", line);
}

void ScnParser::Object() {
    const Token at = tok_;
    if (IsKey("csg")) {
        Take();
        if (AcceptKey("next")) return CsgNext(at);
        if (AcceptKey("ungroup")) return CsgEnd(false, at);
        int op;
        if (AcceptKey("union"))
            op = 0;
        else if (AcceptKey("subtraction"))
            op = 1;
        else if (AcceptKey("intersection"))
            op = 2;
        else
            ParseError();
        return CsgBegin(false, op, at);
    }
    if (IsKey("list")) {
        Take();
        if (AcceptKey("ungroup")) return CsgEnd(true, at);
        return CsgBegin(true, 0, at);
    }
    static const char* kinds[] = {"sphere",  "cube",     "box",        "cone",  "cylinder", "wedge",
                                  "tetra",   "prism",    "pyramid",    "disc",  "ring",     "patch",
                                  "polygon", "triangle", "quadrangle", "torus", "text3d"};
    bool known = false;
    for (const char* k : kinds) known = known || IsKey(k);
    if (!known) ParseError();
    const std::string kind = Take().text;
    // Modifiers may come before the local attributes ("text3d file surface ... data name").
    modifiers_.clear();
    for (const char* m : {"truncated", "open", "normal", "general", "file"})
        if (AcceptKey(m)) modifiers_.push_back(m);
    if (IsKey("surface") || IsKey("transform") || IsKey("refraction") || IsKey("texture") ||
        TextureKind(tok_)) {
        if (++levels_ > kMaxLevels) Fail("too many GROUP LEVELS");
        PushScope(ScopeKind::Local);
        while (!AcceptKey("data"))
            if (!Attribute()) ParseError();
        ObjectData(kind, at);
        PopScope();
        --levels_;
        return;
    }
    ObjectData(kind, at);
}

std::string ScnParser::DataFile(ObjectKind kind, int surface) {
    Vec3 t(0.0), k(1.0);
    if (IsRealStart()) {
        t = Point(false);
        if (IsRealStart()) k = Point(false);
    }
    if (tok_.type != Tok::File) ParseError();
    return HeadWith(kind, surface) + " " + Str(t) + " " + Str(k) + " " + Take().text;
}

void ScnParser::ObjectData(const std::string& kind, const Token& at) {
    const int line = at.line;
    auto nonNull = [&](double v, const char* msg) {
        if (std::fabs(v) < kRoundoff) Fail(at, msg);
        return v;
    };
    if (kind == "sphere") {
        const Vec3 p = Point(false);
        const double r = nonNull(Positive(), "null SPHERE RADIUS");
        Record(Head(ObjectKind::Sphere, line) + " " + Str(p) + " " + Fmt(r), line);
        EmitAttributes(line);
    } else if (kind == "box" || kind == "cube") {
        const Vec3 p = Point(false);
        Vec3 s(Positive());
        if (kind == "box" && IsRealStart()) {
            s.y = Positive();
            s.z = Positive();
        }
        if (s.x < kRoundoff || s.y < kRoundoff || s.z < kRoundoff) Fail(at, "null BOX SIZE");
        Record(Head(ObjectKind::Box, line) + " " + Str(p) + " " + Str(s), line);
        EmitAttributes(line);
    } else if (kind == "cone" || kind == "cylinder") {
        const bool truncated = kind == "cone" && Modifier("truncated");
        const bool open = Modifier("open");
        if (truncated) {
            const Vec3 p1 = Point(false);
            const double r1 = nonNull(Positive(), "null CONE RADIUS");
            const Vec3 p2 = Point(false);
            const double r2 = nonNull(Positive(), "null CONE RADIUS");
            const bool wrapped = !open && WrapClosed(line);
            const Vec3 apex = r1 < r2 ? p1 : p2, base = r1 < r2 ? p2 : p1;
            const double ra = std::min(r1, r2), rb = std::max(r1, r2);
            Record(Head(ObjectKind::Cone, line) + " " + Str(base) + " " + Fmt(rb) + " " +
                       Str(apex) + " " + Fmt(ra),
                   line);
            EmitAttributes(line);
            if (!open) {
                Disc(base, base - apex, rb, line);
                Disc(apex, apex - base, ra, line);
            }
            UnwrapClosed(wrapped, line);
            return;
        }
        const Vec3 a = Point(false);
        const Vec3 b = Point(false);
        const double r = nonNull(Positive(), "null CONE RADIUS");
        if (glm::length(a - b) < kRoundoff) Fail(at, "null CONE HEIGHT");
        const bool cylinder = kind == "cylinder";
        const bool wrapped = !open && WrapClosed(line);
        Record(Head(ObjectKind::Cone, line) + " " + Str(b) + " " + Fmt(r) + " " + Str(a) + " " +
                   Fmt(cylinder ? r : 1e-6 * r),
               line);
        EmitAttributes(line);
        if (!open) {
            Disc(b, b - a, r, line);
            if (cylinder) Disc(a, a - b, r, line);
        }
        UnwrapClosed(wrapped, line);
    } else if (kind == "disc") {
        const Vec3 p = Point(false);
        const Vec3 n = Vector();
        const double r = nonNull(Positive(), "null DISC RADIUS");
        Disc(p, n, r, line);
    } else if (kind == "ring") {
        const Vec3 p = Point(false);
        const Vec3 n = Vector();
        const double r1 = Positive(), r2 = Positive();
        if (r1 < kRoundoff) Fail(at, "null outer RING RADIUS");
        if (r2 < kRoundoff) Fail(at, "null inner RING RADIUS");
        const double ro = std::max(r1, r2), ri = std::min(r1, r2);
        Record(Head(ObjectKind::Cone, line) + " " + Str(p) + " " + Fmt(ro) + " " +
                   Str(p + 0.001 * glm::normalize(n)) + " " + Fmt(ri),
               line);
        EmitAttributes(line);
    } else if (kind == "triangle" || kind == "quadrangle") {
        const bool normal = kind == "triangle" && Modifier("normal");
        const bool general = kind == "triangle" && !normal && Modifier("general");
        if (normal || general) {
            if (Modifier("file")) {
                // Without T and K, scn2sff pops one scope too many (scn.md §14.7): harmless
                // only at the top level.
                if (!IsRealStart() && scopes_.size() > 1)
                    Unsupported(at, std::string("triangle ") + (general ? "general" : "normal") +
                                        " file without a translation inside a scope");
                Record(DataFile(ObjectKind::Triangle, general ? 0 : CurrentSurface(line)), line);
                EmitAttributes(line);
                return;
            }
            std::vector<double> v;
            for (int i = 0; i < 3; ++i) {
                const Vec3 p = Point(false);
                const Vec3 n = Vector();
                for (int k = 0; k < 3; ++k) v.push_back(p[k]);
                for (int k = 0; k < 3; ++k) v.push_back(n[k]);
            }
            std::string data = Join(v);
            if (general) {
                const double refraction = scopes_.back().refraction;
                PushScope(ScopeKind::Local);
                for (int i = 0; i < 3; ++i) {
                    ExpectKey("surface");
                    data += " " + std::to_string(SurfaceForm(false));
                }
                PopScope();
                scopes_.back().refraction = refraction;
            }
            Record(HeadWith(ObjectKind::Triangle, general ? 0 : CurrentSurface(line)) +
                       " 0 0 0 1 1 1 -",
                   line);
            Emit(data, line);
            Emit("", line);
            EmitAttributes(line);
            return;
        }
        const int n = kind == "triangle" ? 3 : 4;
        std::vector<Vec3> v;
        std::vector<int> face;
        for (int i = 0; i < n; ++i) {
            v.push_back(Point(false));
            face.push_back(i + 1);
        }
        PolygonBlock({face}, v, line);
    } else if (kind == "polygon") {
        if (Modifier("file")) {
            Record(DataFile(ObjectKind::Polygon, CurrentSurface(line)), line);
            EmitAttributes(line);
            return;
        }
        const Token countAt = tok_;
        const int n = Integer();
        if (n < 3) Fail(countAt, "not enough VERTICES");
        std::vector<Vec3> v;
        std::vector<int> face;
        for (int i = 0; i < n; ++i) {
            v.push_back(Point(false));
            face.push_back(i + 1);
        }
        if (IsRealStart()) Fail("too many POINTS");
        PolygonBlock({face}, v, line);
    } else if (kind == "patch") {
        if (Modifier("file")) {
            Record(DataFile(ObjectKind::Patch, CurrentSurface(line)), line);
            EmitAttributes(line);
            return;
        }
        std::vector<Vec3> v;
        for (int i = 0; i < 12; ++i) v.push_back(Point(false));
        Record(Head(ObjectKind::Patch, line) + " 0 0 0 1 1 1 -", line);
        Emit("1 2 3 4 5 6 7 8 9 10 11 12", line);
        Emit("", line);
        for (const Vec3& p : v) Emit(Str(p), line);
        Emit("", line);
        EmitAttributes(line);
    } else if (kind == "text3d") {
        if (!Modifier("file") || tok_.type != Tok::File) ParseError();
        Record(Head(ObjectKind::Text, line) + " " + Take().text, line);
        EmitAttributes(line);
    } else if (kind == "wedge") {
        const Vec3 p1 = Point(false), p2 = Point(false), p3 = Point(false);
        const double d = nonNull(Real(), "null WEDGE DEPTH");
        const Vec3 c = glm::cross(p3 - p2, p3 - p1);
        if (glm::length(c) < kRoundoff) Fail(at, "initial 3 VERTICES are colinear");
        const Vec3 n = glm::normalize(c);
        const bool wrapped = WrapClosed(line);
        PolygonBlock({{1, 2, 3}, {4, 6, 5}, {1, 3, 6, 4}, {1, 4, 5, 2}, {3, 2, 5, 6}},
                     {p1, p2, p3, p1 + d * n, p2 + d * n, p3 + d * n}, line);
        UnwrapClosed(wrapped, line);
    } else if (kind == "tetra") {
        const Vec3 p1 = Point(false), p2 = Point(false), p3 = Point(false), p4 = Point(false);
        const bool same = glm::dot(glm::cross(p2 - p1, p3 - p1), p4 - p1) > 0.0;
        const bool wrapped = WrapClosed(line);
        PolygonBlock({{1, 2, 3}, {1, 3, 4}, {1, 4, 2}, {2, 4, 3}},
                     {p1, p2, same ? p4 : p3, same ? p3 : p4}, line);
        UnwrapClosed(wrapped, line);
    } else if (kind == "prism" || kind == "pyramid") {
        PrismOrPyramid(kind == "pyramid", at);
    } else {
        Torus(at);
    }
}

void ScnParser::PrismOrPyramid(bool pyramid, const Token& at) {
    const int line = at.line;
    const bool truncated = pyramid && Modifier("truncated");
    const bool open = Modifier("open");
    if (truncated && !open) ParseError();  // only the open truncated pyramid exists
    const double h = Real();
    if (std::fabs(h) < kRoundoff) Fail(at, pyramid ? "null PYRAMID HEIGHT" : "null PRISM HEIGHT");
    double s = 0.0;
    if (truncated) {
        const Token sAt = tok_;
        s = Unit();
        if (s < kRoundoff) Fail(sAt, "null TRUNCATED PYRAMID SCALE");
    }
    const Token countAt = tok_;
    const int n = Integer();
    if (n < 3) Fail(countAt, "not enough VERTICES");
    std::vector<Vec3> p;
    for (int i = 0; i < n; ++i) p.push_back(Point(false));
    // scn2sff's colinearity test uses the unnormalised edges (scn.md §14.10).
    if (std::fabs(glm::dot(p[0] - p[1], p[2] - p[1])) > 1.0 - kRoundoff)
        Fail(at, "initial 3 VERTICES are colinear");
    const Vec3 t = glm::normalize(glm::cross(p[0] - p[1], p[2] - p[1]));
    Vec3 centroid(0.0);
    for (const Vec3& v : p) centroid += v / static_cast<double>(n);
    const Vec3 apex = centroid + h * t;
    const bool prism = !pyramid || (truncated && s >= 1.0 - kRoundoff);
    std::vector<Vec3> top(n);
    for (int i = 0; i < n; ++i) top[i] = prism ? p[i] + h * t : apex + (p[i] + h * t - apex) * s;
    std::vector<int> all;
    for (int i = 0; i < n; ++i) all.push_back(i + 1);
    const bool wrapped = !open && WrapClosed(line);
    if (pyramid && !prism && !truncated) {
        if (!open) PolygonBlock({all}, p, line);
        for (int i = 0; i < n; ++i) PolygonBlock({{1, 2, 3}}, {p[i], apex, p[(i + 1) % n]}, line);
    } else {
        for (int i = 0; i < n; ++i) {
            const int j = (i + 1) % n;
            PolygonBlock({{1, 2, 3, 4}}, {p[i], top[i], top[j], p[j]}, line);
        }
        if (!open) {
            PolygonBlock({all}, p, line);
            PolygonBlock({all}, std::vector<Vec3>(top.rbegin(), top.rend()), line);
        }
    }
    UnwrapClosed(wrapped, line);
}

void ScnParser::Torus(const Token& at) {
    const int line = at.line;
    const bool open = Modifier("open");
    const double ro = Real(), r = Real();
    if (std::fabs(ro) < kRoundoff || std::fabs(r) < kRoundoff) Fail(at, "null TORUS RADIUS");
    double a0 = 0.0, a1 = 360.0;
    int no = 16, ni = 8;
    if (open || IsRealStart()) {
        a0 = Real();
        a1 = Real();
        if (IsRealStart()) {
            const Token nAt = tok_;
            no = Integer();
            ni = Integer();
            if (no <= 4 || ni <= 4) Fail(nAt, "not enough TORUS SUBDIVISIONS");
        }
    }
    torusFacets_ += static_cast<double>(no) * ni;
    if (torusFacets_ > kMaxTorusFacets)
        Unsupported(at, "tori of more than " + std::to_string(kMaxTorusFacets) +
                            " facets in all (this one has " + std::to_string(no) + " x " +
                            std::to_string(ni) + ")");
    if (a1 < a0) a1 += 360.0 * std::ceil((a0 - a1) / 360.0);
    if (std::fabs(a1 - a0) <= kRoundoff) Fail(at, "no ANGLE");
    if (a1 - a0 > 360.0) Fail(at, "ANGLE more than 360 DEGREES");
    const bool full = std::fabs(a1 - a0) >= 360.0;
    if (!open && full && InCsgOutsideLists())
        Unsupported(at, "a full closed torus inside a CSG tree");
    const bool wrapped = !open && WrapClosed(line);
    auto ring = [&](int i, std::vector<Vec3>* v, Vec3* c) {
        const double th = (a0 + (a1 - a0) * i / no) * M_PI / 180.0;
        v->resize(ni);
        for (int j = 0; j < ni; ++j) {
            const double ph = 2.0 * M_PI * j / ni;
            const double w = ro + r * std::cos(ph);
            (*v)[j] = Vec3(w * std::cos(th), r * std::sin(ph), w * std::sin(th));
        }
        *c = ro * Vec3(std::cos(th), 0.0, std::sin(th));
    };
    const int s = CurrentSurface(line);
    auto tri = [&](const Vec3& p1, const Vec3& c1, const Vec3& p2, const Vec3& c2, const Vec3& p3,
                   const Vec3& c3) {
        Record(HeadWith(ObjectKind::Triangle, s) + " 0 0 0 1 1 1 -", line);
        Emit(Str(p1) + " " + Str(p1 - c1) + " " + Str(p2) + " " + Str(p2 - c2) + " " + Str(p3) +
                 " " + Str(p3 - c3),
             line);
        Emit("", line);
        EmitAttributes(line);
    };
    std::vector<Vec3> v, w;
    Vec3 cv, cw;
    ring(0, &v, &cv);
    for (int i = 1; i <= no; ++i) {
        ring(i, &w, &cw);
        for (int j = 0; j < ni; ++j) {
            const int k = (j + 1) % ni;
            tri(v[j], cv, v[k], cv, w[j], cw);
            tri(w[k], cw, w[j], cw, v[k], cv);
        }
        v.swap(w);
        std::swap(cv, cw);
    }
    if (!open && !full) {
        const Vec3 y(0, 1, 0);
        const Vec3 c0 = ro * Vec3(std::cos(a0 * M_PI / 180), 0, std::sin(a0 * M_PI / 180));
        const Vec3 c1 = ro * Vec3(std::cos(a1 * M_PI / 180), 0, std::sin(a1 * M_PI / 180));
        Disc(c0, glm::cross(c0, y), r, line);
        Disc(c1, glm::cross(y, c1), r, line);
    }
    UnwrapClosed(wrapped, line);
}

// ---- CSG and lists ----

void ScnParser::CsgBegin(bool isList, int op, const Token& at) {
    const int line = at.line;
    bool surfaceGiven = false, refractionGiven = false;
    PushScope(ScopeKind::Local);
    if (!IsKey("group")) {
        while (!AcceptKey("data")) {
            surfaceGiven = surfaceGiven || IsKey("surface");
            refractionGiven = refractionGiven || IsKey("refraction");
            dielectric_ = false;
            if (!Attribute()) ParseError();
            // dielectric and glass surfaces count as a refraction attribute.
            refractionGiven = refractionGiven || dielectric_;
        }
    }
    ExpectKey("group");
    if (isList) {
        for (const Tree& t : trees_)
            if (t.isList) Fail(at, "too many LIST LEVELS");
    } else if (trees_.size() >= 256) {
        Fail(at, "too many CSG LEVELS");
    }
    CurrentSurface(line);
    const Scope& s = scopes_.back();
    const std::string sr = std::to_string(surfaceGiven ? s.surface : 0) + " " +
                           (refractionGiven ? Fmt(s.refraction) : std::string("0"));
    if (isList) {
        Record(Id(ObjectKind::List) + " 0 " + sr + " - list begin 0", line);
    } else {
        int level = 0;
        for (const Tree& t : trees_) level += t.isList ? 0 : 1;
        Record(Id(ObjectKind::Csg) + " 0 " + sr + " " + std::to_string(op) + " - csg begin " +
                   std::to_string(level),
               line);
    }
    EmitAttributes(line);
    PushScope(ScopeKind::Tree);
    trees_.push_back({isList, false, scopes_.size()});
}

void ScnParser::CsgNext(const Token& at) {
    if (trees_.empty() || trees_.back().isList || trees_.back().next) Fail(at, "invalid CSG NEXT");
    if (scopes_.size() != trees_.back().depth) Unsupported(at, "csg next inside a group");
    trees_.back().next = true;
    int level = 0;
    for (size_t i = 0; i + 1 < trees_.size(); ++i) level += trees_[i].isList ? 0 : 1;
    Record(Id(ObjectKind::Csg) + " 1 - csg middle " + std::to_string(level), at.line);
}

void ScnParser::CsgEnd(bool isList, const Token& at) {
    const char* msg = isList ? "invalid LIST END" : "invalid CSG END";
    if (trees_.empty() || trees_.back().isList != isList) Fail(at, msg);
    if (!isList && !trees_.back().next) Fail(at, msg);
    if (scopes_.size() != trees_.back().depth) Unsupported(at, "a tree end inside a group");
    trees_.pop_back();
    PopScope();
    PopScope();
    int level = 0;
    for (const Tree& t : trees_) level += t.isList ? 0 : 1;
    Record(isList ? Id(ObjectKind::List) + " 1 - list end 0        "
                  : Id(ObjectKind::Csg) + " 2 - csg end " + std::to_string(level) + "    ",
           at.line);
}

// Maps a location in the generated SFF text back to the SCN file (or the file the
// preprocessor included).
FileLoc MapLoc(const FileLoc& loc, const std::string& sffName, const ScnSourceMap& source,
               const std::vector<int>& lineMap) {
    if (loc.file() != sffName) return loc;
    const int line = loc.line >= 0 && loc.line < static_cast<int>(lineMap.size())
                         ? lineMap[loc.line]
                         : lineMap.back();
    return source.At(line);
}

// Reads SCN text; `source` says where its lines came from.
Scene ReadScnSource(const std::string& name, std::string text, const ScnSourceMap& source,
                    const std::string& baseDir, Warnings* warnings) {
    std::vector<int> lineMap;
    ScnParser parser(source, name, std::move(text));
    const std::string sff = parser.Translate(&lineMap);
    const std::string sffName = name + " (as SFF)";
    Warnings local;
    Scene scene;
    try {
        scene = ReadSffText(sffName, sff, baseDir, ReaderOptions{}, &local);
    } catch (const InputError& e) {
        throw InputError(MapLoc(e.Loc(), sffName, source, lineMap), e.Message());
    }
    if (warnings)
        for (const Warning& w : local.Entries())
            warnings->Add(MapLoc(w.loc, sffName, source, lineMap), w.message);
    auto map = [&](FileLoc& loc) { loc = MapLoc(loc, sffName, source, lineMap); };
    scene.file = name;
    map(scene.camera.loc);
    map(scene.camera.anglesLoc);
    for (Light& l : scene.lights) map(l.loc);
    for (Surface& s : scene.surfaces) map(s.loc);
    for (Texture& t : scene.textures) map(t.loc);
    for (Object& o : scene.objects) {
        map(o.loc);
        for (FileLoc& l : o.transformLocs) map(l);
        if (auto* p = std::get_if<PolygonBlock>(&o.shape))
            for (FileLoc& l : p->polygonLocs) map(l);
        if (auto* p = std::get_if<PatchBlock>(&o.shape))
            for (FileLoc& l : p->patchLocs) map(l);
        if (auto* t = std::get_if<TriangleBlock>(&o.shape))
            for (TriangleRecord& r : t->triangles) map(r.loc);
        if (auto* t = std::get_if<TextShape>(&o.shape))
            for (TextCommand& c : t->commands) map(c.loc);
    }
    return scene;
}

// Whether to preprocess, and how to word the error of an automatic run.
struct PreprocessChoice {
    bool run = false, automatic = false;
    std::string directive;
    int line = 0;
};

PreprocessChoice Choose(const ScnOptions& options, const std::string& text) {
    using P = ScnOptions::Preprocessor;
    PreprocessChoice c;
    if (options.preprocessor == P::Cpp || options.preprocessor == P::M4) {
        c.run = true;
    } else if (options.preprocessor == P::Auto) {
        c.line = FirstDirectiveLine(text, &c.directive);
        c.run = c.automatic = c.line > 0;
    }
    return c;
}

// Reads SCN text; `file` is the path it was read from, which a preprocessor reads itself so that
// it finds the files it includes beside it ("" for text from elsewhere: the preprocessor reads
// it on its standard input).
Scene ReadScn(const std::string& name, std::string text, const std::string& file,
              const std::string& baseDir, Warnings* warnings, const ScnOptions& options) {
    const PreprocessChoice c = Choose(options, text);
    if (!c.run) return ReadScnSource(name, std::move(text), ScnSourceMap(name), baseDir, warnings);
    PreprocessedScn p = PreprocessScn(options, name, file, file.empty() ? &text : nullptr,
                                      c.automatic, c.directive, c.line, warnings);
    return ReadScnSource(name, std::move(p.text), p.map, baseDir, warnings);
}

}  // namespace

Scene ReadScnText(const std::string& name, std::string text, const std::string& baseDir,
                  Warnings* warnings, const ScnOptions& options) {
    return ReadScn(name, std::move(text), "", baseDir, warnings, options);
}

Scene ReadScnFile(const std::string& path, Warnings* warnings, const ScnOptions& options) {
    SceneSource in = ReadSceneSource(path, "SCN scene");
    return ReadScn(in.name, std::move(in.text), path == "-" ? "" : path, in.folder, warnings,
                   options);
}

}  // namespace sfft
