#include "app/foreign_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace sfft {
namespace {

std::string KindOf(const std::string& bytes) {
    const auto path =
        std::filesystem::temp_directory_path() / ("sfftrace-foreign-" + std::to_string(getpid()));
    std::ofstream(path, std::ios::binary) << bytes;
    const std::string kind = ForeignFileKind(path.string());
    std::filesystem::remove(path);
    return kind;
}

TEST(ForeignFile, NamesWhatAFileIs) {
    EXPECT_EQ(KindOf(std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16)), "a PNG image");
    EXPECT_EQ(KindOf("P6\n2 1\n255\nabcdef"), "a PPM/PGM/PBM image");
    EXPECT_EQ(KindOf(std::string("\x02\x00\x01\x00"
                                 "abcdef",
                                 10)),
              "a PIC image (the reference's output format)");
    EXPECT_EQ(KindOf("#include \"colors.inc\"\ncamera { location <0, 1, -5> }\n"),
              "a POV-Ray scene");
    EXPECT_EQ(KindOf("\x1F\x8B\x08"), "gzip-compressed data (unpack it first)");
    EXPECT_EQ(KindOf("\x7F"
                     "ELF\x02"),
              "an executable program");
    EXPECT_EQ(KindOf(std::string("II*\0", 4)), "a TIFF image");
}

// Bytes that are mostly no text (random data with no NUL byte, which the scene reader would
// quote as a first number) are binary data; text in any language is not.
TEST(ForeignFile, NamesBinaryData) {
    std::string noise;
    for (unsigned i = 0; i < 3000; ++i)
        noise += static_cast<char>(1 + (i * 2654435761u >> 7) % 255);
    EXPECT_EQ(ForeignKind(noise, static_cast<long long>(noise.size())),
              "binary data (most of its first bytes are no text)");
    EXPECT_EQ(KindOf(noise), "binary data (most of its first bytes are no text)");
    EXPECT_EQ(ForeignKind("\xE5\x9C\xBA\xE6\x99\xAF \xE6\xB5\x8B\xE8\xAF\x95\n0 0 10\n", 20), "");
    EXPECT_EQ(ForeignKind("Cena de teste \xE2\x80\x94 a\xC3\xA7\xC3\xA3o\n0 0 10\n", 30), "");
    EXPECT_EQ(ForeignKind("#include \"colors.inc\"\n", 21), "a POV-Ray scene");  // from stdin
}

// A scene is no foreign file, nor is a PIC-sized header whose size does not match.
TEST(ForeignFile, ScenesAreNotForeign) {
    EXPECT_EQ(KindOf("View\n0 0 10\n0 0 0\n0 1 0\n30 30\n"), "");
    EXPECT_EQ(KindOf("v\nfrom 0 0 10\nat 0 0 0\n"), "");
    EXPECT_EQ(KindOf("eye 0 0 10\nsphere 0 0 0 1\n"), "");
    EXPECT_EQ(KindOf(std::string("\x02\x00\x01\x00"
                                 "abcdefg",
                                 11)),
              "");
    EXPECT_EQ(ForeignFileKind("/nonexistent/scene.sff"), "");
}

}  // namespace
}  // namespace sfft
