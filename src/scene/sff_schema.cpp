#include "scene/sff_schema.h"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace sfft {

namespace sff {

const PrimitiveRecord& PrimitiveRecordOf(ObjectKind kind) {
    static const PrimitiveRecord records[] = {
        {ObjectKind::Sphere, "SPHERE", "OBJECT (SPHERE)", 7, false},
        {ObjectKind::Box, "BOX", "OBJECT (BOX)", 9, false},
        {ObjectKind::Patch, "PATCH", "OBJECT (PATCH)", 9, true},
        {ObjectKind::Cone, "CONE", "OBJECT (CONE)", 11, false},
        {ObjectKind::Polygon, "POLYGON", "OBJECT (POLYGON)", 9, true},
        {ObjectKind::Triangle, "TRIANGLE", "OBJECT (TRIANGLE)", 9, true},
        {ObjectKind::Text, "TEXT", "OBJECT (TEXT)", 3, true}};
    static_assert(std::size(records) == static_cast<size_t>(ObjectKind::Text));
    return records[static_cast<int>(kind) - 1];
}

const LightRecord& LightRecordOf(LightType type) {
    static const LightRecord records[] = {{"LIGHT (point)", 7},
                                          {"LIGHT (spot)", 13},
                                          {"LIGHT (extended)", 9},
                                          {"LIGHT (planar)", 15}};
    static_assert(std::size(records) == static_cast<size_t>(LightType::Planar));
    return records[static_cast<int>(type) - 1];
}

namespace {

// A number for each of red, green and blue, of one range.
std::vector<Field> Channels(const char* red, const char* green, const char* blue, double lo = 0.0,
                            double hi = 1.0) {
    return {{red, lo, hi}, {green, lo, hi}, {blue, lo, hi}};
}

std::vector<Field> Concat(std::initializer_list<std::vector<Field>> parts) {
    std::vector<Field> all;
    for (const std::vector<Field>& part : parts) all.insert(all.end(), part.begin(), part.end());
    return all;
}

}  // namespace

const SurfaceRecord& SurfaceRecordOf(int type) {
    static const std::vector<SurfaceRecord> records = [] {
        // Negative red and green are the emitter and noshadow flags.
        const std::vector<Field> color = {{"SURFACE COLOR Red", -1.0, 1.0},
                                          {"SURFACE COLOR Green", -1.0, 1.0},
                                          {"SURFACE COLOR Blue", 0.0, 1.0}};
        const std::vector<Field> transparency = Channels(
            "SURFACE TRANSPARENCY Red", "SURFACE TRANSPARENCY Green", "SURFACE TRANSPARENCY Blue");
        return std::vector<SurfaceRecord>{
            {"SURFACE type 1",
             Concat({color,
                     Channels("SURFACE DIFFUSION Red", "SURFACE DIFFUSION Green",
                              "SURFACE DIFFUSION Blue"),
                     Channels("SURFACE SPECULARITY Red", "SURFACE SPECULARITY Green",
                              "SURFACE SPECULARITY Blue"),
                     {{"SURFACE SPECULARITY PHONG factor", 0.0, 300.0},
                      {"SURFACE METALNESS factor", 0.0, 1.0}},
                     transparency})},
            {"SURFACE type 2",
             Concat({color,
                     Channels("SURFACE SMOOTHNESS Red", "SURFACE SMOOTHNESS Green",
                              "SURFACE SMOOTHNESS Blue"),
                     Channels("SURFACE METALNESS Red", "SURFACE METALNESS Green",
                              "SURFACE METALNESS Blue"),
                     transparency})}};
    }();
    return records[type - 1];
}

Surface SurfaceOfRecord(int type, std::vector<double> written, const FileLoc& loc) {
    Surface s;
    s.type = type;
    s.loc = loc;
    s.written = std::move(written);
    const std::vector<double>& w = s.written;
    s.emitter = w[0] < 0.0;
    s.noshadow = w[1] < 0.0;
    s.color = Rgb(std::fabs(w[0]), std::fabs(w[1]), w[2]);
    if (type == 1) {
        for (int c = 0; c < 3; ++c) {
            s.diffuse[c] = w[3 + c];
            s.specular[c] = std::min(w[6 + c], kNearOne);
            s.transparent[c] = std::min(w[11 + c], kNearOne);
        }
        s.phong = std::max(3.0, w[9]);
        s.metalness = Rgb(w[10]);
        double smooth = 1.0 - 3.0 / s.phong;
        if (smooth < kRoundoff) smooth = 0.0;
        s.diffuseFactor = Rgb(1.0) - smooth * s.metalness;
        return s;
    }
    const Rgb smooth(w[3], w[4], w[5]);
    for (int c = 0; c < 3; ++c) {
        s.metalness[c] = w[6 + c];
        s.transparent[c] = std::min(w[9 + c], kNearOne);
        const double opaque = 1.0 - s.transparent[c];
        s.diffuse[c] = (1.0 - std::pow(smooth[c], 3.0)) * opaque;
        s.specular[c] = opaque - s.diffuse[c];
        s.diffuseFactor[c] = 1.0 - smooth[c] * s.metalness[c];
    }
    s.phong = 9.0 / (1.0 / 10000.0 + 3.0 - smooth.r - smooth.g - smooth.b);
    return s;
}

namespace {

const std::vector<TextureRecord>& TextureRecords() {
    constexpr double big = kCoordMax;
    using F = TextureFile;
    static const std::vector<TextureRecord> records = {
        {TextureType::Null, "null", {}, nullptr, F::None},
        {TextureType::Checker, "checker", {}, "CHECKER SURFACE ID", F::None},
        {TextureType::Blotch, "blotch", {{"BLOTCH SCALE", 0.0, 1.0}}, "BLOTCH SURFACE ID", F::None},
        {TextureType::Bump, "bump", {{"BUMP SCALE", 0.0, big}}, nullptr, F::None},
        {TextureType::Marble, "marble", {}, nullptr, F::ColorMap},
        {TextureType::Fbm,
         "fbm",
         {{"FBM OFFSET", 0.0, 1.0},
          {"FBM SCALE", 0.0, big},
          {"FBM OMEGA", 0.0, 1.0},
          {"FBM LAMBDA", 0.0, big},
          {"FBM THRESHOLD", 0.0, 1.0},
          {"FBM OCTAVES", 0.0, big}},
         nullptr,
         F::ColorMap},
        {TextureType::FbmBump,
         "fbmbump",
         {{"FBM BUMP OFFSET", 0.0, 1.0},
          {"FBM BUMP SCALE", 0.0, big},
          {"FBM BUMP OMEGA", 0.0, 1.0},
          {"FBM BUMP LAMBDA", 0.0, big},
          {"FBM BUMP OCTAVES", 0.0, big}},
         nullptr,
         F::None},
        // A negative red is a grey level: the default wood colour, without green and blue.
        {TextureType::Wood,
         "wood",
         {{"WOOD COLOR Red", -1.0, 1.0},
          {"WOOD COLOR Green", 0.0, 1.0},
          {"WOOD COLOR Blue", 0.0, 1.0}},
         nullptr,
         F::None,
         true},
        {TextureType::Round, "round", {{"ROUND SCALE", 0.0, 1.0}}, nullptr, F::None},
        {TextureType::Bozo, "bozo", {{"BOZO TURBULENCE", 0.0, big}}, nullptr, F::ColorMap},
        {TextureType::Ripples,
         "ripples",
         {{"RIPPLES FREQUENCY", 0.0, big},
          {"RIPPLES PHASE", 0.0, big},
          {"RIPPLES SCALE", 0.0, big}},
         nullptr,
         F::None},
        {TextureType::Waves,
         "waves",
         {{"WAVES FREQUENCY", 0.0, big}, {"WAVES PHASE", 0.0, big}, {"WAVES SCALE", 0.0, big}},
         nullptr,
         F::None},
        {TextureType::Spotted, "spotted", {}, nullptr, F::ColorMap},
        {TextureType::Dents, "dents", {{"DENTS SCALE", 0.0, big}}, nullptr, F::None},
        {TextureType::Agate, "agate", {}, nullptr, F::ColorMap},
        {TextureType::Wrinkles, "wrinkles", {{"WRINKLES SCALE", 0.0, big}}, nullptr, F::None},
        {TextureType::Granite, "granite", {}, nullptr, F::ColorMap},
        {TextureType::Gradient,
         "gradient",
         {{"GRADIENT TURBULENCE", 0.0, big},
          {"GRADIENT DIRECTION X", -big, big},
          {"GRADIENT DIRECTION Y", -big, big},
          {"GRADIENT DIRECTION Z", -big, big}},
         nullptr,
         F::ColorMap,
         false,
         1},
        {TextureType::ImageMap,
         "imagemap",
         {{"IMAGE MAP TURBULENCE", 0.0, big},
          {"IMAGE MAP Mode", 0.0, big},
          {"IMAGE MAP U Axis", 1.0, 3.0, true},
          {"IMAGE MAP V Axis", 1.0, 3.0, true}},
         nullptr,
         F::Image},
        {TextureType::Gloss, "gloss", {{"GLOSS SCALE", 0.0, big}}, nullptr, F::None},
        {TextureType::Bump3,
         "bump3",
         {{"BUMP3 SCALE", 0.0, big}, {"BUMP3 SIZE", 0.0, big}},
         nullptr,
         F::None},
    };
    return records;
}

}  // namespace

const TextureRecord& TextureRecordOf(TextureType type) {
    return TextureRecords()[static_cast<size_t>(type)];
}

std::optional<TextureType> TextureTypeNamed(std::string_view name) {
    for (const TextureRecord& record : TextureRecords())
        if (name == record.name) return record.type;
    return std::nullopt;
}

size_t TextureNumbers(const Texture& texture) {
    const TextureRecord& record = TextureRecordOf(texture.type);
    if (record.aloneWhenNegative && !texture.params.empty() && texture.params[0] < 0.0) return 1;
    return record.numbers.size();
}

const std::vector<TextCommandRecord>& TextCommandRecords() {
    using K = TextCommand::Kind;
    // In TextCommand::Kind's order.
    static const std::vector<TextCommandRecord> records = {
        {K::Spacing, "SPACING", 1, nullptr},       {K::Orientation, "ORIENTATION", 9, nullptr},
        {K::Scale, "SCALE", 3, nullptr},           {K::Font, "FONT", 0, "file name"},
        {K::Encoding, "ENCODING", 0, "file name"}, {K::At, "AT", 3, "quoted string"}};
    return records;
}

const TextCommandRecord& TextCommandRecordOf(TextCommand::Kind kind) {
    return TextCommandRecords()[static_cast<size_t>(kind)];
}

}  // namespace sff

const char* ObjectKindName(ObjectKind kind) {
    if (kind == ObjectKind::Csg) return "CSG";
    if (kind == ObjectKind::List) return "LIST";
    const int id = static_cast<int>(kind);
    return id >= 1 && id <= static_cast<int>(ObjectKind::Text) ? sff::PrimitiveRecordOf(kind).name
                                                               : "?";
}

const char* TextureTypeName(TextureType type) {
    return sff::TextureRecordOf(type).name;
}

}  // namespace sfft
