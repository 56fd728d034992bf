// The scene layer: the SFF schema that the reader, the writer, the SCN translation and the
// textures share, the names of kinds and types, and the view checks of every reader.
#include "scene/scene.h"

#include <gtest/gtest.h>

#include <sstream>

#include "scene/sff_schema.h"
#include "sff/lexer.h"
#include "sff/reader.h"
#include "sff/writer.h"

namespace sfft {
namespace {

const char* kScene =
    "title\n0 0 10\n0 0 0\n0 1 0\n30 30\nColors\n0 0 0\n0 0 0\nLights\n\n"
    "Surfaces\n1 1 1 1 0.5 0.5 0.5 0 0 0 3 0 0 0 0\n\nObjects\n1 1 1 0 0 0 1\n";
const char* kIdentity = " 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1";

Scene ReadText(const std::string& text) {
    Warnings warnings;
    return ReadSffText("t.sff", text, "", ReaderOptions{}, &warnings);
}

// The message of the InputError that `act` throws.
template <typename Act>
std::string ErrorFrom(Act act) {
    try {
        act();
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

std::string ErrorOf(const std::string& text) {
    return ErrorFrom([&] { ReadText(text); });
}

constexpr int kTextureTypes = static_cast<int>(TextureType::Bump3) + 1;

TEST(SffSchema, TextureRecordsAreFoundByNumberAndName) {
    for (int i = 0; i < kTextureTypes; ++i) {
        const TextureType type = static_cast<TextureType>(i);
        EXPECT_EQ(sff::TextureRecordOf(type).type, type) << i;
        EXPECT_EQ(sff::TextureTypeNamed(TextureTypeName(type)), type) << i;
    }
    EXPECT_EQ(std::string(TextureTypeName(TextureType::ImageMap)), "imagemap");
    EXPECT_FALSE(sff::TextureTypeNamed("checkers").has_value());
    for (const sff::TextCommandRecord& record : sff::TextCommandRecords())
        EXPECT_EQ(&sff::TextCommandRecordOf(record.kind), &record) << record.word;
}

// A record 64 with the numbers of its type's schema, each inside its range.
std::string TextureLine(TextureType type) {
    const sff::TextureRecord& record = sff::TextureRecordOf(type);
    std::ostringstream line;
    line << "64 " << static_cast<int>(type) << " 1" << kIdentity;
    int axis = 1;
    for (const sff::Field& field : record.numbers)
        line << ' ' << (field.axis ? axis++ : std::min(field.hi, std::max(field.lo, 0.5)));
    if (record.surface) line << " 1";
    if (record.file == sff::TextureFile::ColorMap) line << " -";
    if (record.file == sff::TextureFile::Image) line << ' ' << __FILE__;  // resolved, not read
    return line.str();
}

// The reader reads by the schema and the writer writes by it: each type's record reads to as
// many numbers as its schema lists, and what the writer makes of them reads back the same.
TEST(SffSchema, ReaderAndWriterFollowTheTextureRecords) {
    for (int i = 0; i < kTextureTypes; ++i) {
        const TextureType type = static_cast<TextureType>(i);
        const Scene scene = ReadText(std::string(kScene) + TextureLine(type) + "\n");
        ASSERT_EQ(scene.textures.size(), 1u) << i;
        const Texture& t = scene.textures[0];
        EXPECT_EQ(t.type, type);
        EXPECT_EQ(t.params.size(), sff::TextureRecordOf(type).numbers.size()) << i;
        EXPECT_EQ(sff::TextureNumbers(t), t.params.size()) << i;
        std::ostringstream written;
        WriteSff(scene, written);
        const Scene again = ReadText(written.str());
        ASSERT_EQ(again.textures.size(), 1u) << written.str();
        EXPECT_EQ(again.textures[0].params, t.params) << written.str();
    }
}

TEST(SffSchema, TextureChecksBeyondTheRanges) {
    auto texture = [](const std::string& numbers) {
        return std::string(kScene) + "64 " + numbers + "\n";
    };
    // Wood: a negative red is the default colour and stands alone.
    const Scene wood = ReadText(texture("7 1" + std::string(kIdentity) + " -0.5"));
    EXPECT_EQ(wood.textures[0].params, std::vector<double>{-0.5});
    EXPECT_EQ(sff::TextureNumbers(wood.textures[0]), 1u);
    EXPECT_EQ(ErrorOf(texture("17 1" + std::string(kIdentity) + " 0 0 0 0 -")),
              "t.sff:16: no GRADIENT DIRECTION: the direction is zero");
    EXPECT_EQ(ErrorOf(texture("18 1" + std::string(kIdentity) + " 0 0 1 4 x")),
              "t.sff:16: bad IMAGE MAP V Axis 4 (1 = X, 2 = Y, 3 = Z)");
    EXPECT_EQ(ErrorOf(texture("18 1" + std::string(kIdentity) + " 0 0 2 2 x")),
              "t.sff:16: same IMAGE MAP U and V Axis");
}

// Each number of a surface record is read with the name and range of its schema field.
TEST(SffSchema, SurfaceRecordsNameEachNumber) {
    for (int type = 1; type <= 2; ++type) {
        const std::vector<sff::Field>& fields = sff::SurfaceRecordOf(type).numbers;
        for (size_t bad = 0; bad < fields.size(); ++bad) {
            std::string record = std::to_string(type);
            for (size_t i = 0; i < fields.size(); ++i) record += i == bad ? " 400" : " 0.5";
            std::string text = kScene;
            text.replace(text.find("1 1 1 1 0.5"),
                         std::string("1 1 1 1 0.5 0.5 0.5 0 0 0 3 0 0 0 0").size(), record);
            EXPECT_EQ(ErrorOf(text), "t.sff:12: " + std::string(fields[bad].name) +
                                         " 400 is above " + FormatNumber(fields[bad].hi));
        }
    }
}

TEST(Scene, KindAndTypeNames) {
    EXPECT_EQ(std::string(ObjectKindName(ObjectKind::Triangle)), "TRIANGLE");
    EXPECT_EQ(std::string(ObjectKindName(ObjectKind::List)), "LIST");
    EXPECT_EQ(std::string(TextureTypeName(TextureType::FbmBump)), "fbmbump");
}

TEST(Scene, ViewFaults) {
    const Vec3 eye(0, 0, 10), look(0, 0, 0);
    EXPECT_EQ(FindViewFault(eye, look, Vec3(0, 1, 0)), ViewFault::None);
    EXPECT_EQ(FindViewFault(eye, eye, Vec3(0, 1, 0)), ViewFault::EyeAtLook);
    EXPECT_EQ(FindViewFault(eye, look, Vec3(0)), ViewFault::NoUp);
    EXPECT_EQ(FindViewFault(eye, look, Vec3(0, 0.05, 1)), ViewFault::UpAlongGaze);  // 2.9°
    EXPECT_EQ(FindViewFault(eye, look, Vec3(0, 0.1, 1)), ViewFault::None);          // 5.7°

    Camera camera;
    camera.eye = eye;
    camera.look = look;
    camera.loc = FileLoc{"v.sff", 2};
    const FileLoc upLoc{"v.sff", 4};
    auto error = [&](const Vec3& up) {
        camera.up = up;
        return ErrorFrom([&] { CheckView(camera, upLoc); });
    };
    EXPECT_EQ(error(Vec3(0, 1, 0)), "no error");
    EXPECT_EQ(error(Vec3(0)), "v.sff:4: no UP VECTOR (it is zero)");
    EXPECT_EQ(error(Vec3(0, 0, -1)),
              "v.sff:4: bad UP VECTOR: it is within 5 degrees of the view direction");
    camera.look = eye;
    EXPECT_EQ(error(Vec3(0, 1, 0)), "v.sff:2: EYE POINT equal to LOOK POINT");
}

}  // namespace
}  // namespace sfft
