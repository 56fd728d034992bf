#include "image/image_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "util/error.h"

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

namespace sfft {
namespace {

// A new, empty folder of this process under the temporary directory.
std::filesystem::path ScratchDir(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("sfftrace-" + name + "-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

// A 2x1 image of one grey.
ByteImage TwoPixels() {
    ByteImage img;
    img.width = 2;
    img.height = 1;
    img.pixels.assign(6, 200);
    return img;
}

TEST(ImageIo, ReferenceQuantisation) {
    EXPECT_EQ(QuantizeByte(0.5f), 128);
    EXPECT_EQ(QuantizeByte(255.5f / 256.0f), 255);
    EXPECT_EQ(QuantizeByte(2.0f), 255);
    EXPECT_EQ(QuantizeByte(-1.0f), 0);
    EXPECT_EQ(QuantizeByte(std::nanf("")), 0);
    // Every level's rounding boundary and the floats either side of it, as lround rounds them.
    for (int level = 0; level < 256; ++level) {
        const float boundary = (static_cast<float>(level) + 0.5f) / 256.0f;
        for (float v : {std::nextafter(boundary, 0.0f), boundary, std::nextafter(boundary, 1.0f)})
            EXPECT_EQ(QuantizeByte(v), std::lround(std::min(255.0, 256.0 * v))) << v;
    }
}

TEST(ImageIo, QuantizeBytesIsQuantizeByteOnEveryValue) {
    std::vector<float> values = {0.0f,
                                 -0.0f,
                                 -1.0f,
                                 2.0f,
                                 1e30f,
                                 -1e30f,
                                 std::nanf(""),
                                 std::numeric_limits<float>::infinity(),
                                 -std::numeric_limits<float>::infinity(),
                                 std::numeric_limits<float>::denorm_min()};
    for (int level = 0; level < 256; ++level) {
        const float boundary = (static_cast<float>(level) + 0.5f) / 256.0f;
        values.insert(values.end(), {std::nextafter(boundary, 0.0f), boundary,
                                     std::nextafter(boundary, 1.0f), level / 255.0f});
    }
    values.push_back(0.3f);  // a count that leaves a tail after the groups of four
    std::vector<unsigned char> bytes(values.size());
    QuantizeBytes(values.data(), values.size(), bytes.data());
    for (size_t i = 0; i < values.size(); ++i)
        EXPECT_EQ(bytes[i], QuantizeByte(values[i])) << values[i];
}

TEST(ImageIo, PicRoundTripAndLayout) {
    Image img;
    img.width = 300;
    img.height = 200;
    img.pixels.assign(300 * 200 * 3, 0.25f);
    img.pixels[0] = 1.0f;
    const auto path = (std::filesystem::temp_directory_path() / "sfftrace_test.pic").string();
    WriteImage(path, img, FormatForPath(path, ImageFormat::Ppm));
    EXPECT_EQ(std::filesystem::file_size(path), 180004u);
    std::ifstream in(path, std::ios::binary);
    unsigned char header[4];
    in.read(reinterpret_cast<char*>(header), 4);
    EXPECT_EQ(header[0], 0x2c);
    EXPECT_EQ(header[1], 0x01);
    EXPECT_EQ(header[2], 0xc8);
    EXPECT_EQ(header[3], 0x00);
    const Image back = ReadPic(path);
    EXPECT_EQ(back.width, 300);
    EXPECT_EQ(back.height, 200);
    EXPECT_FLOAT_EQ(back.pixels[0], 255.0f / 256.0f);
    EXPECT_FLOAT_EQ(back.pixels[3], 64.0f / 256.0f);
    std::filesystem::remove(path);
}

TEST(ImageIo, PpmHeaderAndFormats) {
    EXPECT_EQ(FormatForPath("a.PIC", ImageFormat::Ppm), ImageFormat::Pic);
    EXPECT_EQ(FormatForPath("a.ppm", ImageFormat::Pic), ImageFormat::Ppm);
    EXPECT_EQ(FormatForPath("a.png", ImageFormat::Pic), ImageFormat::Png);
    EXPECT_EQ(FormatForPath("a.tif", ImageFormat::Pic), ImageFormat::Oiio);
    EXPECT_EQ(FormatForPath("-", ImageFormat::Ppm), ImageFormat::Ppm);
    Image img{16, 16, Image::Pixels(16 * 16 * 3, 0.5f)};
    const auto path = (std::filesystem::temp_directory_path() / "sfftrace_test.ppm").string();
    WriteImage(path, img, ImageFormat::Ppm);
    std::ifstream in(path, std::ios::binary);
    std::string header(13, '\0');
    in.read(header.data(), 13);
    EXPECT_EQ(header, "P6\n16\n16\n255\n");
    std::filesystem::remove(path);
}

// A render that keeps only 8-bit pixels writes the same files as one that quantises its float
// image while writing; the 8-bit pixels cannot go where float pixels would be written.
TEST(ImageIo, BytePixelsWriteTheSameFiles) {
    Image floats{97, 61, {}};
    floats.pixels.resize(97 * 61 * 3);
    for (size_t i = 0; i < floats.pixels.size(); ++i)
        floats.pixels[i] = static_cast<float>((i * 2654435761u) % 1000) / 900.0f - 0.05f;
    ByteImage bytes{floats.width, floats.height, {}};
    bytes.pixels.resize(floats.pixels.size());
    QuantizeBytes(floats.pixels.data(), floats.pixels.size(), bytes.pixels.data());
    const auto dir = std::filesystem::temp_directory_path();
    auto contents = [](const std::filesystem::path& path) {
        std::ifstream in(path, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(in), {});
    };
    for (const char* ext : {".pic", ".ppm", ".png"}) {
        const auto a = dir / (std::string("sfftrace_floats") + ext);
        const auto b = dir / (std::string("sfftrace_bytes") + ext);
        WriteImage(a.string(), floats, FormatForPath(a.string(), ImageFormat::Pic));
        WriteImage(b.string(), bytes, FormatForPath(b.string(), ImageFormat::Pic));
        EXPECT_GT(contents(a).size(), 100u) << ext;
        EXPECT_EQ(contents(a), contents(b)) << ext;
        std::filesystem::remove(a);
        std::filesystem::remove(b);
    }
    const auto tiff = (dir / "sfftrace_bytes.tif").string();
    EXPECT_THROW(WriteImage(tiff, bytes, ImageFormat::Oiio), OutputError);
    EXPECT_FALSE(std::filesystem::exists(tiff));
}

TEST(ImageIo, ExrKeepsUnclampedFloats) {
    Image img{16, 16, Image::Pixels(16 * 16 * 3, 3.5f)};
    const auto path = (std::filesystem::temp_directory_path() / "sfftrace_test.exr").string();
    WriteImage(path, img, ImageFormat::Oiio);
    const Image back = ReadImage(path);
    EXPECT_FLOAT_EQ(back.pixels[5], 3.5f);
    std::filesystem::remove(path);
}

// The PNG written here reads back through OpenImageIO to the reference's quantised bytes.
TEST(ImageIo, PngRoundTripsThroughOpenImageIo) {
    Image img{37, 5, {}};
    for (int i = 0; i < 37 * 5 * 3; ++i) img.pixels.push_back(static_cast<float>(i % 97) / 96.0f);
    img.pixels[7] = std::nanf("");
    const auto path = (std::filesystem::temp_directory_path() / "sfftrace_test.png").string();
    WriteImage(path, img, FormatForPath(path, ImageFormat::Pic));
    const Image back = ReadImage(path);
    ASSERT_EQ(back.width, 37);
    ASSERT_EQ(back.height, 5);
    for (size_t i = 0; i < img.pixels.size(); ++i)
        ASSERT_EQ(QuantizeByte(back.pixels[i] * 255.0f / 256.0f), QuantizeByte(img.pixels[i]))
            << "sample " << i;

    WriteMask(path, 37, 5, std::vector<float>(37 * 5, 0.5f));
    const Image mask = ReadImage(path);
    EXPECT_NEAR(mask.pixels[3 * 40 + 2], 128.0f / 255.0f, 1e-6);
    std::filesystem::remove(path);
}

// A failed write names the user's file and the system's reason, never the temporary name.
TEST(ImageIo, FailedWriteLeavesNoFile) {
    Image img{16, 16, Image::Pixels(16 * 16 * 3, 0.5f)};
    for (const char* path : {"/nonexistent-dir/x.png", "/nonexistent-dir/x.pic"}) {
        try {
            WriteImage(path, img, FormatForPath(path, ImageFormat::Pic));
            ADD_FAILURE() << path << " was written";
        } catch (const OutputError& e) {
            EXPECT_EQ(std::string(e.what()),
                      std::string(path) + ": cannot write: No such file or directory");
        }
        EXPECT_FALSE(std::filesystem::exists(path));
    }
    EXPECT_THROW(WriteImage("/nonexistent-dir/x.tif", img, ImageFormat::Oiio), OutputError);
}

// Images replace what is at their path: a file (removed first, see ReplaceFile) or a
// symbolic link (the link itself, as rename does); a directory stays and the write fails.
TEST(ImageIo, WriteReplacesFilesAndLinksButNotDirectories) {
    namespace fs = std::filesystem;
    const fs::path dir = ScratchDir("replace");
    const ByteImage img = TwoPixels();
    const fs::path fresh = dir / "fresh.pic", file = dir / "a.pic";
    WriteImage(fresh.string(), img, ImageFormat::Pic);
    const auto size = fs::file_size(fresh);
    std::ofstream(file) << "an older and longer file";
    WriteImage(file.string(), img, ImageFormat::Pic);
    EXPECT_EQ(fs::file_size(file), size);
    const fs::path other = dir / "other", link = dir / "link.pic";
    std::ofstream(other) << "kept";
    fs::create_symlink(other, link);
    WriteImage(link.string(), img, ImageFormat::Pic);
    EXPECT_FALSE(fs::is_symlink(link));
    EXPECT_EQ(fs::file_size(link), size);
    EXPECT_EQ(fs::file_size(other), 4u);
    const fs::path sub = dir / "sub.pic";
    fs::create_directory(sub);
    EXPECT_THROW(WriteImage(sub.string(), img, ImageFormat::Pic), OutputError);
    EXPECT_TRUE(fs::is_directory(sub));
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 5);
    fs::remove_all(dir);
}

// A PIC written as the render goes is open for the whole render: a signal that ends the
// process then must not leave its temporary file behind.
TEST(ImageIoDeathTest, SignalLeavesNoTemporaryFile) {
    namespace fs = std::filesystem;
    const fs::path dir = ScratchDir("signal");
    const std::string out = (dir / "out.pic").string();
    EXPECT_EXIT(
        {
            FrameWriter writer(out, ImageFormat::Pic);
            writer.BeginFrame(2, 1);
            if (std::distance(fs::directory_iterator(dir), fs::directory_iterator()) != 1) _exit(2);
            raise(SIGTERM);
        },
        testing::KilledBySignal(SIGTERM), "");
    EXPECT_TRUE(fs::is_empty(dir));
    fs::remove_all(dir);
}

// libpng prints its own errors to stderr; a truncated PNG's must reach the user only through
// the located message the reader builds.
TEST(ImageIo, TruncatedPngSaysSoThroughItsError) {
    const std::filesystem::path dir = ScratchDir("truncated-png");
    const std::string full = (dir / "full.png").string(), cut = (dir / "cut.png").string();
    Image img{32, 32, Image::Pixels(32 * 32 * 3, 0.5f)};
    for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<float>(i % 7) / 7;
    WriteImage(full, img, ImageFormat::Png);
    std::ifstream in(full, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    testing::internal::CaptureStderr();
    std::string message;
    try {
#if defined(__SANITIZE_ADDRESS__)
        // OpenImageIO's PNG reader leaks a string when libpng jumps out of a truncated file.
        __lsan::ScopedDisabler notOurLeak;
#endif
        ReadImage(cut);
    } catch (const InputError& e) {
        message = e.what();
    }
    const std::string printed = testing::internal::GetCapturedStderr();
    EXPECT_NE(message.find("cannot read IMAGE (" + cut + ")"), std::string::npos) << message;
    EXPECT_NE(message.find("Read error"), std::string::npos) << message;
    EXPECT_EQ(printed, "");
    std::filesystem::remove_all(dir);
}

// The files of one run land together: nothing moves into place before Commit, a folder in
// one target's place stops them all, and what is not committed is removed.
TEST(StagedFiles, AllOrNothing) {
    namespace fs = std::filesystem;
    const fs::path dir = ScratchDir("staged");
    const ByteImage img = TwoPixels();
    const fs::path a = dir / "a.pic", b = dir / "b.png", blocked = dir / "blocked.pic";
    {
        StagedFiles staged;
        WriteImage(a.string(), img, ImageFormat::Pic, &staged);
        WriteImage(b.string(), img, ImageFormat::Png, &staged);
        EXPECT_FALSE(fs::exists(a));
        EXPECT_FALSE(fs::exists(b));
        staged.Commit();
    }
    EXPECT_TRUE(fs::exists(a));
    EXPECT_TRUE(fs::exists(b));
    fs::remove(a);
    fs::remove(b);
    fs::create_directory(blocked);
    {
        StagedFiles staged;
        WriteImage(a.string(), img, ImageFormat::Pic, &staged);
        WriteMask(blocked.string(), 2, 1, {0.0f, 1.0f}, &staged);
        try {
            staged.Commit();
            ADD_FAILURE() << "committed over a folder";
        } catch (const OutputError& e) {
            EXPECT_EQ(std::string(e.what()), blocked.string() + ": cannot write: Is a directory");
        }
    }
    {
        StagedFiles staged;  // given up: an error elsewhere in the run
        WriteImage(b.string(), img, ImageFormat::Png, &staged);
        EXPECT_THROW(staged.Stage(b.string()), OutputError);  // one target, written twice
    }
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
    EXPECT_TRUE(fs::is_directory(blocked));
    fs::remove_all(dir);
}

TEST(StagedFiles, CheckWritableNamesTheReason) {
    auto message = [](const std::string& target) {
        try {
            CheckWritable(target);
        } catch (const OutputError& e) {
            return std::string(e.what());
        }
        return std::string("writable");
    };
    EXPECT_EQ(message("/nonexistent-dir/x.png"),
              "/nonexistent-dir/x.png: cannot write: No such file or directory");
    EXPECT_EQ(message(std::filesystem::temp_directory_path().string()),
              std::filesystem::temp_directory_path().string() + ": cannot write: Is a directory");
    EXPECT_EQ(message((std::filesystem::temp_directory_path() / "x.png").string()), "writable");
}

// However many files a run stages (a movie stages one per frame), a signal removes them all.
TEST(StagedFilesDeathTest, SignalRemovesEveryStagedFile) {
    namespace fs = std::filesystem;
    const fs::path dir = ScratchDir("staged-signal");
    EXPECT_EXIT(
        {
            StagedFiles staged;
            for (int frame = 1; frame <= 40; ++frame)
                std::ofstream(staged.Stage((dir / ("f" + std::to_string(frame) + ".pic")).string()))
                    << "frame";
            if (std::distance(fs::directory_iterator(dir), fs::directory_iterator()) != 40)
                _exit(2);
            raise(SIGTERM);
        },
        testing::KilledBySignal(SIGTERM), "");
    EXPECT_TRUE(fs::is_empty(dir));
    fs::remove_all(dir);
}

}  // namespace
}  // namespace sfft
