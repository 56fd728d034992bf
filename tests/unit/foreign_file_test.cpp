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
