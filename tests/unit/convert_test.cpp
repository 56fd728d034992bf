#include "app/convert.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "image/image_io.h"
#include "util/error.h"

namespace sfft {
namespace {

std::string Bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A PIC converted to PNG and back is the same file; the PNG holds the bytes a render of the
// same picture writes to PNG.
TEST(Convert, PicThroughPngIsByteForByte) {
    namespace fs = std::filesystem;
    const fs::path dir =
        fs::temp_directory_path() / ("sfftrace-convert-" + std::to_string(getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    ByteImage image;
    image.width = 16;
    image.height = 9;
    for (int i = 0; i < 16 * 9 * 3; ++i) image.pixels.push_back(static_cast<unsigned char>(i * 37));
    WriteImage((dir / "a.pic").string(), image, ImageFormat::Pic);
    WriteImage((dir / "render.png").string(), image, ImageFormat::Png);
    ConvertImage((dir / "a.pic").string(), (dir / "a.png").string());
    EXPECT_EQ(Bytes(dir / "a.png"), Bytes(dir / "render.png"));
    ConvertImage((dir / "a.png").string(), (dir / "b.pic").string());
    EXPECT_EQ(Bytes(dir / "b.pic"), Bytes(dir / "a.pic"));
    ConvertImage((dir / "a.png").string(), (dir / "c.ppm").string());
    ConvertImage((dir / "c.ppm").string(), (dir / "c.pic").string());
    EXPECT_EQ(Bytes(dir / "c.pic"), Bytes(dir / "a.pic"));
    EXPECT_THROW(ConvertImage((dir / "missing.pic").string(), (dir / "x.png").string()),
                 InputError);
    EXPECT_THROW(ConvertImage((dir / "a.pic").string(), (dir / "no" / "x.png").string()),
                 OutputError);
    EXPECT_FALSE(fs::exists(dir / "x.png"));
    fs::remove_all(dir);
}

// What convert refuses it names as a render does: the input as "IN: cannot read: REASON", and
// an output that nothing writes before the input is read.
TEST(Convert, ErrorsNameTheFileAndTheReason) {
    auto message = [](const std::string& in, const std::string& out) {
        try {
            ConvertImage(in, out);
        } catch (const std::runtime_error& e) {
            return std::string(e.what());
        }
        return std::string("converted");
    };
    const std::string out = (std::filesystem::temp_directory_path() / "x.png").string();
    EXPECT_EQ(message("nosuch.pic", out), "nosuch.pic: cannot read: No such file or directory");
    const std::string refused = message("nosuch.pic", "x.xyz");
    EXPECT_EQ(refused.rfind("x.xyz: cannot write: no image format is written as '.xyz' (", 0), 0u)
        << refused;
}

}  // namespace
}  // namespace sfft
