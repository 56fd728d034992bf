// SFF 3D text (object 7): outline fonts (.ppf), character encodings (.ppe), the reference's
// layout of AT strings, and each glyph as a prism extruded from its outline and solved exactly.
//
// Font file: glyphs `/NAME ncontours`, then per contour `nsegments` and that many segments,
// `l x y` (a line) or `c x y x1 y1 x2 y2` (a cubic Bezier with controls x1 y1, x2 y2). Every
// segment names its own start point; it ends where the next one starts, and the last one where
// the contour's first one starts. Encoding file: lines `CODE/NAME`, CODE a byte value.
#pragma once

#include <array>
#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/ray.h"
#include "scene/scene.h"
#include "util/error.h"

namespace sfft {

using Vec2 = glm::dvec2;

// One outline segment from p[0] to p[3]. A line keeps p[1] and p[2] at its thirds, so every
// segment is also an exact cubic Bezier.
struct GlyphSegment {
    bool cubic = false;
    std::array<Vec2, 4> p;
};

// A glyph in font units, filled by the even-odd rule (as the reference's crossing count).
struct GlyphOutline {
    std::string name;
    std::vector<std::vector<GlyphSegment>> contours;
    Vec2 lower{0.0}, upper{0.0};  // exact bounds of the outline; upper.x is the advance width
};

struct Font {
    std::string file;
    std::map<std::string, std::shared_ptr<const GlyphOutline>> glyphs;  // by PostScript name
};

struct Encoding {
    std::string file;
    std::array<std::string, 256> names;  // glyph name of each character code; empty: none
};

// Parse file contents; `file` names the errors. Both throw InputError with the line.
Font ParseFont(const std::string& file, const std::string& text);
Encoding ParseEncoding(const std::string& file, const std::string& text);
// Read and parse a file; `namedAt` is where the scene names it (for "unable to open").
Font LoadFont(const std::string& path, const FileLoc& namedAt);
Encoding LoadEncoding(const std::string& path, const FileLoc& namedAt);

// One placed glyph. The glyph frame point (x, y, z), with (x, y) in font units and z in
// [0, depth], lies at origin + frame * (x, y, z) in the object's space.
struct GlyphPrism {
    std::shared_ptr<const GlyphOutline> outline;
    Vec3 origin{0.0};
    glm::dmat3 frame{1.0};    // columns: direction * scale x, up * scale y, unit depth vector
    glm::dmat3 inverse{1.0};  // frame^-1
    double depth = 1.0;       // scale z; may be zero (flat text) or negative
    // --compat=rtrace: the reference's box around the glyph; only rays that meet it hit the
    // glyph (the reference tests the box first, and it need not hold the whole glyph).
    std::optional<Bounds3> referenceBox;
};

Bounds3 GlyphBounds(const GlyphPrism& g);

// The glyph's box as the reference computes it (textrace.c's calc_size and calc_englob), in
// font units: x from 0 (not the outline's smallest x) to the largest x, y from `lower.y` to the
// largest y. Its smallest y misses the low part of a cubic segment that also raises the
// largest y so far (the reference updates the smallest only when the largest did not change),
// so the box can cut off the bottom of a glyph: zurichcg's C, whose first segment dips lowest.
void ReferenceGlyphBox(const GlyphOutline& g, Vec2* lower, Vec2* upper);

// The world box of a glyph box (`lower`, `upper` in font units) for prism `g`.
Bounds3 GlyphBoxBounds(const GlyphPrism& g, const Vec2& lower, const Vec2& upper);

struct GlyphCrossing {
    double t;
    bool entering;
    Vec3 normal;  // unit, pointing out of the solid
};

// Every crossing of the ray's whole line with the solid glyph, in increasing t: entry, exit,
// entry, exit, ... (for CSG). `crossings` is cleared first.
void GlyphCrossings(const GlyphPrism& g, const Ray& ray, std::vector<GlyphCrossing>* crossings);

struct GlyphHit {
    double t;
    Vec3 normal;  // unit, pointing out of the solid
};

// The nearest crossing in (tMin, tMax). As NearestRoot: when the ray starts on this glyph
// (`fromSurface`), the crossing nearest zero is the start point itself and is dropped, unless
// it lies too far from zero to be one (then rounding lost the start point's own crossing).
bool GlyphNearestHit(const GlyphPrism& g, const Ray& ray, double tMin, double tMax,
                     bool fromSurface, GlyphHit* hit);

// What the text objects of one scene share. The reference keeps SPACING, ORIENTATION, SCALE,
// FONT and ENCODING from one text object to the next; each font and encoding is read once.
struct TextContext {
    TextContext() = default;
    TextContext(const TextContext&) = delete;  // `font` and `encoding` point into the maps
    TextContext& operator=(const TextContext&) = delete;
    TextContext(TextContext&&) = default;
    TextContext& operator=(TextContext&&) = default;

    std::map<std::string, Font> fonts;  // by resolved path
    std::map<std::string, Encoding> encodings;
    std::optional<double> spacing;
    std::optional<glm::dmat3> orientation;  // columns: unit direction, up, depth
    std::optional<Vec3> scale;
    const Font* font = nullptr;
    const Encoding* encoding = nullptr;
};

// Runs the commands of one text object and lays out its glyphs, one prism per glyph.
std::vector<GlyphPrism> BuildText(const TextShape& text, TextContext* context);

}  // namespace sfft
