// The schema of SFF's records (sff.md §7-§13), written once: for each kind of record its number,
// its name, the numbers it holds and the reference's range of each. The SFF reader reads by it,
// the SFF writer checks what it writes against it, the SCN translation names the records it
// writes by it, and the textures take their numbers in the order it gives.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

#include "scene/scene.h"
#include "util/roundoff.h"

namespace sfft::sff {

// The reference's limits.
constexpr double kCoordMax = 100000.0;        // X_MAX: points, vectors, matrices
constexpr double kSizeMax = kCoordMax * 0.5;  // radii and half sizes
using sfft::kRoundoff;                        // ROUNDOFF: what counts as zero
constexpr double kScaleMax = 2147483647.0;    // MAXINT: block scales, counts, vertex indices
constexpr double kRefractionMax = 300.0;      // refraction indices
constexpr double kNearOne = 0.95;             // where specular and transparent factors stop
constexpr double kViewAngleMin = 0.5;         // a view's half-angles, degrees
constexpr double kViewAngleMax = 89.5;
constexpr double kBrightnessMax = 300.0;    // light channels, either sign
constexpr double kSpotAngleMax = 180.0;     // a spot's illumination angle, degrees
constexpr double kSpotFactorMax = 300.0;    // and its lighting factor (from 1)
constexpr double kLightSamplesMax = 256.0;  // extended and planar lights' samples

// The records of the Objects section that are neither primitives nor groups (those are numbered
// by ObjectKind).
constexpr int kTextureRecord = 64;
constexpr int kTransformationRecord = 65;

// A number of a record: the name the reader's messages give it, and the range the reference
// accepts. An axis code is read as an integer and must be 1 (X), 2 (Y) or 3 (Z).
struct Field {
    const char* name;
    double lo, hi;
    bool axis = false;
};

// The primitives' records (sff.md §12): the kind's name and the record's in messages, the
// numbers of the record, its ID included, and whether a data file name follows them.
struct PrimitiveRecord {
    ObjectKind kind;
    const char* name;    // "SPHERE"
    const char* record;  // "OBJECT (SPHERE)", whole: a reader names a record once per object
    int numbers;
    bool dataFile;
};
// For ObjectKind::Sphere to ObjectKind::Text.
const PrimitiveRecord& PrimitiveRecordOf(ObjectKind kind);

// A light's record (sff.md §9): its name in messages and its numbers, the ID included.
struct LightRecord {
    const char* name;
    int numbers;
};
const LightRecord& LightRecordOf(LightType type);

// A surface's record (sff.md §10): its name in messages and the numbers after its type, which
// Surface::written keeps.
struct SurfaceRecord {
    const char* name;
    std::vector<Field> numbers;
};
// For surface types 1 and 2.
const SurfaceRecord& SurfaceRecordOf(int type);
// The surface that a record of `type` (1 or 2) with these numbers (as its schema lists them, in
// range) stands for: what the reference derives from them when it reads the record.
Surface SurfaceOfRecord(int type, std::vector<double> written, const FileLoc& loc);

// What a texture record holds after its object and matrix (sff.md §13), in this order: numbers,
// a surface index, then a file name.
enum class TextureFile { None, ColorMap, Image };  // a colour map may be "-": none

struct TextureRecord {
    TextureType type;            // its number, the TEXTURE ID
    const char* name;            // lower case: messages, and SCN's word for the type
    std::vector<Field> numbers;  // Texture::params, in file order
    const char* surface;         // the name of the surface index that follows, or nullptr
    TextureFile file;
    // A negative first number stands alone (wood: the default colour, not a red).
    bool aloneWhenNegative = false;
    // The first of three numbers that give a direction, which must not be zero; -1: none.
    int direction = -1;
};
const TextureRecord& TextureRecordOf(TextureType type);
// The type SCN and messages call `name` ("checker"); none for an unknown name.
std::optional<TextureType> TextureTypeNamed(std::string_view name);
// How many numbers `texture` holds by its record: fewer than the record's fields where its
// first number stands alone.
size_t TextureNumbers(const Texture& texture);

// One command of a text3d command list (sff.md §12): its word, the numbers after it, and what
// follows them.
struct TextCommandRecord {
    TextCommand::Kind kind;
    const char* word;  // upper case, as written
    int numbers;
    const char* alsoNeeds;  // "file name" (FONT, ENCODING), "quoted string" (AT), or nullptr
};
const std::vector<TextCommandRecord>& TextCommandRecords();
const TextCommandRecord& TextCommandRecordOf(TextCommand::Kind kind);

}  // namespace sfft::sff
