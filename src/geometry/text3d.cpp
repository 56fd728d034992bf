#include "geometry/text3d.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <glm/common.hpp>
#include <glm/matrix.hpp>
#include <sstream>
#include <utility>

#include "util/text_file.h"

namespace sfft {

namespace {

// The reference's threshold for null and linearly dependent ORIENTATION vectors.
constexpr double kTiny = 1e-8;

// ---- Cubic Bezier curves, in one or two dimensions ----

template <class T>
T Bezier(const T& b0, const T& b1, const T& b2, const T& b3, double t) {
    const double s = 1.0 - t;
    return (s * s * s) * b0 + (3.0 * s * s * t) * b1 + (3.0 * s * t * t) * b2 + (t * t * t) * b3;
}

template <class T>
T BezierDerivative(const T& b0, const T& b1, const T& b2, const T& b3, double t) {
    const double s = 1.0 - t;
    return (3.0 * s * s) * (b1 - b0) + (6.0 * s * t) * (b2 - b1) + (3.0 * t * t) * (b3 - b2);
}

// The parameters in (0, 1), ascending, where a one-dimensional cubic Bezier turns.
int Turns(double b0, double b1, double b2, double b3, double t[2]) {
    // The derivative over 3 is a t^2 + 2 h t + d0.
    const double d0 = b1 - b0, d1 = b2 - b1, d2 = b3 - b2;
    const double a = d0 - 2.0 * d1 + d2, h = d1 - d0;
    double roots[2];
    int n = 0;
    if (a == 0.0) {
        if (h != 0.0) roots[n++] = -d0 / (2.0 * h);
    } else {
        const double disc = h * h - a * d0;
        if (disc >= 0.0) {
            const double q = -(h + std::copysign(std::sqrt(disc), h));  // no cancellation
            roots[n++] = q / a;
            if (q != 0.0) roots[n++] = d0 / q;
        }
    }
    int count = 0;
    for (int i = 0; i < n; ++i)
        if (roots[i] > 0.0 && roots[i] < 1.0) t[count++] = roots[i];
    if (count == 2 && t[0] > t[1]) std::swap(t[0], t[1]);
    return count;
}

// The root of a cubic Bezier that is monotonic on [lo, hi] and changes side there (a value on
// zero counts as positive): Newton steps, falling back to bisection outside the bracket.
double MonotoneRoot(const std::array<double, 4>& b, double lo, double hi, double fLo, double fHi) {
    const bool loPositive = fLo >= 0.0;
    double t = lo + (hi - lo) * (fLo / (fLo - fHi));
    for (int i = 0; i < 64; ++i) {
        const double f = Bezier(b[0], b[1], b[2], b[3], t);
        if (f == 0.0) return t;
        ((f >= 0.0) == loPositive ? lo : hi) = t;
        double next = t - f / BezierDerivative(b[0], b[1], b[2], b[3], t);
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        if (std::fabs(next - t) <= 1e-15) return next;
        t = next;
    }
    return t;
}

// ---- Font files ----

// White-space separated tokens, with the line of the latest for errors.
class FontTokens {
  public:
    FontTokens(const std::string& file, const std::string& text) : file_(file), text_(text) {}

    // Skips white space; false at the end of the file.
    bool More() {
        for (; pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_])); ++pos_)
            if (text_[pos_] == '\n') ++line_;
        return pos_ < text_.size();
    }

    std::string Next(const std::string& what) {
        if (!More()) Fail("the file ends where " + what + " should be");
        tokenLine_ = line_;
        const size_t start = pos_;
        while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_])))
            ++pos_;
        return text_.substr(start, pos_ - start);
    }

    double Number(const std::string& what) {
        const std::string token = Next(what);
        char* end;
        const double value = std::strtod(token.c_str(), &end);
        if (*end != '\0' || !std::isfinite(value))
            Fail("expected " + what + ", found '" + Excerpt(token) + "'");
        return value;
    }

    // A count of at least one, of items that take at least `itemBytes` characters each (with
    // the white space before them): a large count the rest of the file cannot hold is refused
    // before room for it is made (small ones fail where the file runs out, a clearer place).
    int Count(const std::string& what, size_t itemBytes) {
        const std::string token = Next(what);
        char* end;
        const long value = std::strtol(token.c_str(), &end, 10);
        if (*end != '\0' || end == token.c_str() || value > INT_MAX)
            Fail("expected " + what + ", found '" + Excerpt(token) + "'");
        if (value < 1) Fail(what + " must be at least 1, found " + token);
        const size_t left = text_.size() - pos_;
        if (value > 4096 && static_cast<size_t>(value) > (left + 1) / itemBytes)
            Fail(what + " is " + token + ", more than the rest of the file holds (" +
                 std::to_string(left) + " bytes)");
        return static_cast<int>(value);
    }

    [[noreturn]] void Fail(const std::string& message) const {
        throw InputError(FileLoc{file_, tokenLine_}, message);
    }

  private:
    const std::string& file_;
    const std::string& text_;
    size_t pos_ = 0;
    int line_ = 1, tokenLine_ = 1;
};

Vec2 ReadPoint(FontTokens& tokens, const std::string& what) {
    const double x = tokens.Number(what);
    return Vec2(x, tokens.Number(what));
}

void ExtendBounds(const GlyphSegment& s, GlyphOutline* g) {
    g->lower = glm::min(g->lower, glm::min(s.p[0], s.p[3]));
    g->upper = glm::max(g->upper, glm::max(s.p[0], s.p[3]));
    if (!s.cubic) return;
    for (int axis = 0; axis < 2; ++axis) {
        double t[2];
        const int n = Turns(s.p[0][axis], s.p[1][axis], s.p[2][axis], s.p[3][axis], t);
        for (int i = 0; i < n; ++i) {
            const double v = Bezier(s.p[0][axis], s.p[1][axis], s.p[2][axis], s.p[3][axis], t[i]);
            g->lower[axis] = std::min(g->lower[axis], v);
            g->upper[axis] = std::max(g->upper[axis], v);
        }
    }
}

std::shared_ptr<GlyphOutline> ParseGlyph(FontTokens& tokens, const std::string& head) {
    auto glyph = std::make_shared<GlyphOutline>();
    glyph->name = head.substr(1);
    const std::string ofGlyph = " of glyph " + head;
    // The shortest contour is "1 l X Y", the shortest segment "l X Y", each with white space.
    const int contours = tokens.Count("the number of contours" + ofGlyph, 8);
    for (int c = 1; c <= contours; ++c) {
        const std::string ofContour = " of contour " + std::to_string(c) + ofGlyph;
        const int segments = tokens.Count("the number of segments" + ofContour, 6);
        std::vector<GlyphSegment> contour(segments);
        for (GlyphSegment& s : contour) {
            const std::string type = tokens.Next("a segment type ('l' or 'c')" + ofContour);
            const std::string coordinate = "a coordinate" + ofContour;
            if (type != "l" && type != "c")
                tokens.Fail("unknown segment type '" + Excerpt(type) + "'" + ofContour +
                            ": 'l' (line) or 'c' (cubic Bezier)");
            s.cubic = type == "c";
            s.p[0] = ReadPoint(tokens, coordinate);
            if (s.cubic) {
                s.p[1] = ReadPoint(tokens, coordinate);
                s.p[2] = ReadPoint(tokens, coordinate);
            }
        }
        for (int i = 0; i < segments; ++i) {
            GlyphSegment& s = contour[i];
            s.p[3] = contour[(i + 1) % segments].p[0];
            if (!s.cubic) {
                s.p[1] = s.p[0] + (s.p[3] - s.p[0]) / 3.0;
                s.p[2] = s.p[3] - (s.p[3] - s.p[0]) / 3.0;
            }
        }
        glyph->contours.push_back(std::move(contour));
    }
    glyph->lower = glyph->upper = glyph->contours[0][0].p[0];
    for (const auto& contour : glyph->contours)
        for (const GlyphSegment& s : contour) ExtendBounds(s, glyph.get());
    return glyph;
}

// ---- Encoding files ----

std::string Trim(const std::string& s) {
    const char* space = " \t\r\f\v";
    const size_t first = s.find_first_not_of(space);
    if (first == std::string::npos) return {};
    return s.substr(first, s.find_last_not_of(space) - first + 1);
}

// ---- Intersection ----

// Where a 2D line crosses the outline (t along the line), or a depth cap (contour -1).
struct EdgeCrossing {
    double t;
    int contour = -1, segment = 0;
    double u = 0.0;  // segment parameter
};

double Cross(const Vec2& a, const Vec2& b) {
    return a.x * b.y - a.y * b.x;
}

// The crossings of the line o + t dir with every contour, unsorted. A point on the line counts
// as lying on its positive side, the same for every segment that shares it, so each closed
// contour is crossed an even number of times and the even-odd pairing never slips.
void LineCrossings(const GlyphOutline& g, const Vec2& o, const Vec2& dir,
                   std::vector<EdgeCrossing>* out) {
    const double dd = glm::dot(dir, dir);
    auto add = [&](const GlyphSegment& s, int contour, int segment, double u) {
        const Vec2 p =
            s.cubic ? Bezier(s.p[0], s.p[1], s.p[2], s.p[3], u) : s.p[0] + u * (s.p[3] - s.p[0]);
        out->push_back({glm::dot(p - o, dir) / dd, contour, segment, u});
    };
    for (int c = 0; c < static_cast<int>(g.contours.size()); ++c) {
        const std::vector<GlyphSegment>& contour = g.contours[c];
        for (int i = 0; i < static_cast<int>(contour.size()); ++i) {
            const GlyphSegment& s = contour[i];
            std::array<double, 4> side;  // signed distances times |dir|
            for (int k = 0; k < 4; ++k) side[k] = Cross(dir, s.p[k] - o);
            if (!s.cubic) {
                if ((side[0] >= 0.0) != (side[3] >= 0.0))
                    add(s, c, i, side[0] / (side[0] - side[3]));
                continue;
            }
            // Split at the turns of the distance into monotonic pieces.
            double bounds[4] = {0.0};
            const int turns = Turns(side[0], side[1], side[2], side[3], bounds + 1);
            bounds[turns + 1] = 1.0;
            double fLo = side[0];
            for (int k = 0; k <= turns; ++k) {
                const double fHi = k == turns
                                       ? side[3]
                                       : Bezier(side[0], side[1], side[2], side[3], bounds[k + 1]);
                if ((fLo >= 0.0) != (fHi >= 0.0))
                    add(s, c, i, MonotoneRoot(side, bounds[k], bounds[k + 1], fLo, fHi));
                fLo = fHi;
            }
        }
    }
}

// The solid's crossings along the ray, sorted; even indices enter, odd ones leave. The result
// lives in thread-local storage until the thread's next call.
const std::vector<EdgeCrossing>& SolidCrossings(const GlyphPrism& g, const Ray& ray) {
    thread_local std::vector<EdgeCrossing> edges, solid;
    edges.clear();
    solid.clear();
    const Vec3 o = g.inverse * (ray.org - g.origin);
    const Vec3 d = g.inverse * ray.dir;  // not unit: t stays the ray's own parameter
    // The slab between the two caps.
    const double zLo = std::min(0.0, g.depth), zHi = std::max(0.0, g.depth);
    double zIn = -HUGE_VAL, zOut = HUGE_VAL;
    if (d.z != 0.0) {
        zIn = (zLo - o.z) / d.z;
        zOut = (zHi - o.z) / d.z;
        if (zIn > zOut) std::swap(zIn, zOut);
    } else if (o.z < zLo || o.z > zHi) {
        return solid;
    }
    const Vec2 o2(o), d2(d);
    // Running along the depth axis the ray keeps its outline point, so only whether that
    // point is inside matters; a line along x through it tells.
    const bool alongDepth = glm::dot(d2, d2) <= 1e-24 * glm::dot(d, d);
    LineCrossings(*g.outline, o2, alongDepth ? Vec2(1.0, 0.0) : d2, &edges);
    std::sort(edges.begin(), edges.end(),
              [](const EdgeCrossing& a, const EdgeCrossing& b) { return a.t < b.t; });
    for (size_t i = 0; i + 1 < edges.size(); i += 2) {
        const EdgeCrossing& in = edges[i];
        const EdgeCrossing& out = edges[i + 1];
        if (alongDepth) {
            if (in.t <= 0.0 && out.t >= 0.0) {
                solid.push_back({zIn});
                solid.push_back({zOut});
                break;
            }
            continue;
        }
        if (!(in.t < out.t)) continue;  // a tangent touch
        if (std::max(in.t, zIn) > std::min(out.t, zOut)) continue;
        solid.push_back(in.t >= zIn ? in : EdgeCrossing{zIn});
        solid.push_back(out.t <= zOut ? out : EdgeCrossing{zOut});
    }
    return solid;
}

Vec3 OutwardNormal(const GlyphPrism& g, const EdgeCrossing& c, const Vec3& dir, bool entering) {
    Vec3 local(0.0, 0.0, 1.0);
    if (c.contour >= 0) {
        const GlyphSegment& s = g.outline->contours[c.contour][c.segment];
        Vec2 tangent = BezierDerivative(s.p[0], s.p[1], s.p[2], s.p[3], c.u);
        // At a cusp (a control point on its end point) the tangent is the limit beside it.
        if (tangent == Vec2(0.0))
            tangent = BezierDerivative(s.p[0], s.p[1], s.p[2], s.p[3],
                                       c.u < 0.5 ? c.u + 1e-6 : c.u - 1e-6);
        local = Vec3(tangent.y, -tangent.x, 0.0);
    }
    const Vec3 n = glm::normalize(glm::transpose(g.inverse) * local);
    // Even-odd filling gives contours no reliable winding, so the ray tells outside from in.
    const double along = glm::dot(n, dir);
    return (entering ? along > 0.0 : along < 0.0) ? -n : n;
}

// ---- Layout ----

glm::dmat3 ReadOrientation(const TextCommand& cmd) {
    static const char* const kNames[3] = {"text direction", "up vector", "depth vector"};
    glm::dmat3 axes;
    for (int i = 0; i < 3; ++i) {
        const Vec3 v(cmd.numbers.at(3 * i), cmd.numbers.at(3 * i + 1), cmd.numbers.at(3 * i + 2));
        const double length = glm::length(v);
        if (length < kTiny)
            throw InputError(cmd.loc,
                             std::string("ORIENTATION: the ") + kNames[i] + " is a null vector");
        axes[i] = v / length;
    }
    if (std::fabs(glm::determinant(axes)) < kTiny)
        throw InputError(cmd.loc,
                         "ORIENTATION: the text direction, up and depth vectors are linearly "
                         "dependent");
    return axes;
}

template <class T, T (*Load)(const std::string&, const FileLoc&)>
const T* Cached(std::map<std::string, T>* cache, const TextCommand& cmd) {
    auto it = cache->find(cmd.text);
    if (it == cache->end()) it = cache->emplace(cmd.text, Load(cmd.text, cmd.loc)).first;
    return &it->second;
}

void LayOut(const TextCommand& cmd, const TextContext& ctx, std::vector<GlyphPrism>* prisms) {
    const char* missing = !ctx.orientation ? "ORIENTATION"
                          : !ctx.scale     ? "SCALE"
                          : !ctx.spacing   ? "SPACING"
                          : !ctx.font      ? "FONT"
                          : !ctx.encoding  ? "ENCODING"
                                           : nullptr;
    if (missing) throw InputError(cmd.loc, std::string("AT before any ") + missing);
    const glm::dmat3& axes = *ctx.orientation;
    const Vec3& scale = *ctx.scale;
    GlyphPrism prism;
    prism.origin = Vec3(cmd.numbers.at(0), cmd.numbers.at(1), cmd.numbers.at(2));
    prism.frame = glm::dmat3(axes[0] * scale.x, axes[1] * scale.y, axes[2]);
    prism.inverse = glm::inverse(prism.frame);
    prism.depth = scale.z;
    // The pen moves by a glyph's width (its largest x) plus the spacing, or by half a unit
    // plus the spacing for a blank, in units of the x scale.
    const Vec3 unit = prism.frame[0];
    const std::string& s = cmd.text;
    for (size_t i = 0; i < s.size(); ++i) {
        if (s[i] == ' ') {
            prism.origin += unit * (0.5 + *ctx.spacing);
            continue;
        }
        std::string name;
        if (s[i] == '/') {
            const size_t end = s.find('/', i + 1);
            if (end == std::string::npos)
                throw InputError(
                    cmd.loc, "AT string: no '/' closes the glyph name at '" + s.substr(i) + "'");
            name = s.substr(i + 1, end - i - 1);
            i = end;
        } else {
            const auto code = static_cast<unsigned char>(s[i]);
            name = ctx.encoding->names[code];
            if (name.empty())
                throw InputError(cmd.loc,
                                 "AT string: character " +
                                     (std::isprint(code) ? "'" + std::string(1, s[i]) + "' " : "") +
                                     "(code " + std::to_string(code) +
                                     ") is not in the encoding file " + ctx.encoding->file);
        }
        const auto glyph = ctx.font->glyphs.find(name);
        if (glyph == ctx.font->glyphs.end())
            throw InputError(
                cmd.loc, "AT string: no glyph '" + name + "' in the font file " + ctx.font->file);
        prism.outline = glyph->second;
        prisms->push_back(prism);
        prism.origin += unit * (prism.outline->upper.x + *ctx.spacing);
    }
}

}  // namespace

Font ParseFont(const std::string& file, const std::string& text) {
    Font font;
    font.file = file;
    FontTokens tokens(file, text);
    while (tokens.More()) {
        const std::string head = tokens.Next("a glyph");
        if (head[0] != '/') tokens.Fail("expected a glyph '/NAME', found '" + Excerpt(head) + "'");
        if (head.size() == 1) tokens.Fail("glyph name missing after '/'");
        std::shared_ptr<GlyphOutline> glyph = ParseGlyph(tokens, head);
        // The reference searches from the top, so the first of two equal names wins.
        font.glyphs.emplace(glyph->name, std::move(glyph));
    }
    if (font.glyphs.empty()) throw InputError(FileLoc{file, 0}, "no glyphs in the font file");
    return font;
}

Encoding ParseEncoding(const std::string& file, const std::string& text) {
    Encoding encoding;
    encoding.file = file;
    std::istringstream in(text);
    std::string line;
    int number = 0, entries = 0;
    while (std::getline(in, line)) {
        ++number;
        const std::string entry = Trim(line);
        if (entry.empty()) continue;
        const FileLoc loc{file, number};
        char* end;
        const long code = std::strtol(entry.c_str(), &end, 10);
        while (*end == ' ' || *end == '\t') ++end;
        if (end == entry.c_str() || *end != '/')
            throw InputError(loc, "expected 'CODE/NAME', found '" + Excerpt(entry) + "'");
        if (code < 0 || code > 255)
            throw InputError(
                loc, "character code " + std::to_string(code) + " is not a byte value (0..255)");
        const std::string name = Trim(end + 1);
        if (name.empty()) throw InputError(loc, "glyph name missing after '/'");
        if (name.find_first_of(" \t") != std::string::npos)
            throw InputError(loc, "glyph name '" + name + "' contains white space");
        encoding.names[code] = name;  // a later line wins, as in the reference
        ++entries;
    }
    if (entries == 0) throw InputError(FileLoc{file, 0}, "no character codes in the encoding file");
    return encoding;
}

Font LoadFont(const std::string& path, const FileLoc& namedAt) {
    return ParseFont(path, ReadTextFile(path, namedAt, "FONT"));
}

Encoding LoadEncoding(const std::string& path, const FileLoc& namedAt) {
    return ParseEncoding(path, ReadTextFile(path, namedAt, "ENCODING"));
}

Bounds3 GlyphBoxBounds(const GlyphPrism& g, const Vec2& lower, const Vec2& upper) {
    Bounds3 b;
    for (int i = 0; i < 8; ++i) {
        const Vec3 corner((i & 1) ? upper.x : lower.x, (i & 2) ? upper.y : lower.y,
                          (i & 4) ? g.depth : 0.0);
        b.Extend(g.origin + g.frame * corner);
    }
    return b;
}

Bounds3 GlyphBounds(const GlyphPrism& g) {
    return GlyphBoxBounds(g, g.outline->lower, g.outline->upper);
}

void ReferenceGlyphBox(const GlyphOutline& g, Vec2* lower, Vec2* upper) {
    const Vec2 first = g.contours[0][0].p[0];
    double width = first.x, bottom = first.y, top = first.y;
    for (const auto& contour : g.contours)
        for (const GlyphSegment& s : contour) {
            // A line counts its start point (its end is the next segment's start); a cubic its
            // exact extent.
            Vec2 lo = s.p[0], hi = s.p[0];
            if (s.cubic) {
                lo = glm::min(s.p[0], s.p[3]);
                hi = glm::max(s.p[0], s.p[3]);
                for (int axis = 0; axis < 2; ++axis) {
                    double t[2];
                    const int n = Turns(s.p[0][axis], s.p[1][axis], s.p[2][axis], s.p[3][axis], t);
                    for (int i = 0; i < n; ++i) {
                        const double v =
                            Bezier(s.p[0][axis], s.p[1][axis], s.p[2][axis], s.p[3][axis], t[i]);
                        lo[axis] = std::min(lo[axis], v);
                        hi[axis] = std::max(hi[axis], v);
                    }
                }
            }
            width = std::max(width, hi.x);
            if (hi.y > top)
                top = hi.y;
            else if (lo.y < bottom)
                bottom = lo.y;
        }
    *lower = Vec2(0.0, bottom);
    *upper = Vec2(width, top);
}

void GlyphCrossings(const GlyphPrism& g, const Ray& ray, std::vector<GlyphCrossing>* crossings) {
    crossings->clear();
    const std::vector<EdgeCrossing>& solid = SolidCrossings(g, ray);
    for (size_t i = 0; i < solid.size(); ++i) {
        const bool entering = i % 2 == 0;
        crossings->push_back({solid[i].t, entering, OutwardNormal(g, solid[i], ray.dir, entering)});
    }
}

bool GlyphNearestHit(const GlyphPrism& g, const Ray& ray, double tMin, double tMax,
                     bool fromSurface, GlyphHit* hit) {
    const std::vector<EdgeCrossing>& solid = SolidCrossings(g, ray);
    size_t start = solid.size();  // the crossing at the ray's own start point, if any
    if (fromSurface && !solid.empty()) {
        start = 0;
        for (size_t i = 1; i < solid.size(); ++i)
            if (std::fabs(solid[i].t) < std::fabs(solid[start].t)) start = i;
        // Far from zero it is a real crossing: the start point's own was lost to rounding.
        const Bounds3 b = GlyphBounds(g);
        const double scale = glm::length(b.upper - b.lower) + glm::length(ray.org - g.origin);
        if (std::fabs(solid[start].t) > 1e-9 * scale) start = solid.size();
    }
    for (size_t i = 0; i < solid.size(); ++i) {
        if (i == start || !(solid[i].t > tMin && solid[i].t < tMax)) continue;
        *hit = {solid[i].t, OutwardNormal(g, solid[i], ray.dir, i % 2 == 0)};
        return true;
    }
    return false;
}

std::vector<GlyphPrism> BuildText(const TextShape& text, TextContext* context) {
    std::vector<GlyphPrism> prisms;
    for (const TextCommand& cmd : text.commands) {
        switch (cmd.kind) {
            case TextCommand::Kind::Spacing:
                context->spacing = cmd.numbers.at(0);
                break;
            case TextCommand::Kind::Orientation:
                context->orientation = ReadOrientation(cmd);
                break;
            case TextCommand::Kind::Scale: {
                const Vec3 scale(cmd.numbers.at(0), cmd.numbers.at(1), cmd.numbers.at(2));
                if (scale.x == 0.0 || scale.y == 0.0)
                    throw InputError(cmd.loc, "SCALE: x and y must not be zero");
                context->scale = scale;
                break;
            }
            case TextCommand::Kind::Font:
                context->font = Cached<Font, LoadFont>(&context->fonts, cmd);
                break;
            case TextCommand::Kind::Encoding:
                context->encoding = Cached<Encoding, LoadEncoding>(&context->encodings, cmd);
                break;
            case TextCommand::Kind::At:
                LayOut(cmd, *context, &prisms);
                break;
        }
    }
    return prisms;
}

}  // namespace sfft
