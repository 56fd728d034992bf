#include "image/image_io.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "util/error.h"

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <optional>
#include <random>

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

// Writes `text` to the file at `path` in one write, as /proc/self/uid_map takes it.
bool WriteWhole(const char* path, const std::string& text) {
    const int fd = open(path, O_WRONLY);
    const bool written = fd >= 0 && ::write(fd, text.data(), text.size()) == ssize_t(text.size());
    if (fd >= 0) close(fd);
    return written;
}

// Runs `write` in a child process that sees `dir` as a tmpfs of 64 KiB, in a mount namespace of
// its own; returns the text `write` returned, or nothing where mounting is not permitted (neither
// root nor a user namespace): the caller skips.
std::optional<std::string> OnAFullDisk(const std::filesystem::path& dir,
                                       const std::function<std::string()>& write) {
    int out[2];
    if (pipe(out) != 0) return std::nullopt;
    const pid_t child = fork();
    if (child < 0) {
        close(out[0]);
        close(out[1]);
        return std::nullopt;
    }
    if (child == 0) {
        close(out[0]);
        const std::string uid = std::to_string(getuid()), gid = std::to_string(getgid());
        const bool mountable =
            unshare(CLONE_NEWNS) == 0 || (unshare(CLONE_NEWUSER | CLONE_NEWNS) == 0 &&
                                          WriteWhole("/proc/self/setgroups", "deny") &&
                                          WriteWhole("/proc/self/uid_map", "0 " + uid + " 1") &&
                                          WriteWhole("/proc/self/gid_map", "0 " + gid + " 1"));
        if (!mountable || mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0 ||
            mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=64k") != 0)
            _exit(77);
        const std::string said = write();
        const bool sent = ::write(out[1], said.data(), said.size()) == ssize_t(said.size());
        _exit(sent ? 0 : 1);
    }
    close(out[1]);
    std::string said;
    char piece[512];
    for (ssize_t n; (n = read(out[0], piece, sizeof piece)) > 0;) said.append(piece, n);
    close(out[0]);
    int status = 0;
    waitpid(child, &status, 0);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 77) return std::nullopt;
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
    return said;
}

// A full disk is named as the system names it, also where the image library's own message
// does not (OpenEXR's "Failed to write pixel data ...", libtiff's "Write error at scanline").
TEST(ImageIo, FullDiskSaysSo) {
    const std::filesystem::path dir = ScratchDir("full-disk");
    Image img{256, 256, Image::Pixels(256 * 256 * 3)};
    std::mt19937 random(19);  // noise: no compression makes it fit
    for (float& v : img.pixels) v = std::uniform_real_distribution<float>(0.0f, 1.0f)(random);
    const std::optional<std::string> said = OnAFullDisk(dir, [&] {
        std::string messages;
        for (const char* name : {"o.exr", "o.tif", "o.png", "o.pic"}) {
            const std::string path = (dir / name).string();
            try {
                WriteImage(path, img, FormatForPath(path, ImageFormat::Pic));
                messages += path + " was written\n";
            } catch (const OutputError& e) {
                messages += std::string(e.what()) + "\n";
            }
        }
        return messages;
    });
    std::filesystem::remove_all(dir);
    if (!said) GTEST_SKIP() << "no tmpfs can be mounted here (neither root nor a user namespace)";
    for (const char* name : {"o.exr", "o.tif", "o.png", "o.pic"})
        EXPECT_NE(said->find((dir / name).string() + ": cannot write: No space left on device"),
                  std::string::npos)
            << *said;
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
    EXPECT_EQ(message.rfind(cut + ": cannot read: ", 0), 0u) << message;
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
    // A FIFO (or a device) at the target would be renamed over, not written to.
    const std::filesystem::path dir = ScratchDir("fifo");
    const std::string fifo = (dir / "out.ppm").string();
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    EXPECT_EQ(message(fifo), fifo + ": cannot write: it is a FIFO, not a regular file");
    const ByteImage img = TwoPixels();
    EXPECT_THROW(WriteImage(fifo, img, ImageFormat::Ppm), OutputError);
    EXPECT_TRUE(std::filesystem::is_fifo(fifo));
    std::filesystem::remove_all(dir);
}

// An output name no writer takes is refused before anything is rendered, naming the extension
// and those that are written; the reference's formats and PNG never ask OpenImageIO.
TEST(ImageIo, CheckImageOutputKnowsTheWrittenFormats) {
    const std::string dir = std::filesystem::temp_directory_path().string();
    auto message = [](const std::string& path, ImageFormat format) {
        try {
            CheckImageOutput(path, format);
        } catch (const OutputError& e) {
            return std::string(e.what());
        }
        return std::string("writable");
    };
    for (const char* name : {"/a.pic", "/a.ppm", "/a.png", "/a.exr", "/a.TIF", "/a.jpg", "/a"})
        EXPECT_EQ(message(dir + name, FormatForPath(name, ImageFormat::Pic)), "writable") << name;
    EXPECT_EQ(message("-", ImageFormat::Pic), "writable");
    EXPECT_EQ(message(dir + "/m.msk", MaskFormatForPath("m.msk")), "writable");
    const std::string refused = message(dir + "/out.Xyz", ImageFormat::Oiio);
    EXPECT_EQ(refused.rfind(dir + "/out.Xyz: cannot write: no image format is written as '.Xyz' "
                                  "(sfftrace writes .pic, .ppm, .png and OpenImageIO's .exr, .tif, "
                                  ".jpg, ",
                            0),
              0u)
        << refused;
    EXPECT_EQ(refused.find(".png,"), std::string::npos) << refused;  // said once, as sfftrace's
    EXPECT_EQ(message("/nonexistent-dir/out.xyz", ImageFormat::Oiio),
              "/nonexistent-dir/out.xyz: cannot write: No such file or directory");
}

// Input images that cannot be read say so in the form of every other file: "PATH: cannot read:
// REASON", the system's reason where there is one.
TEST(ImageIo, UnreadableImagesNameTheFileAndTheReason) {
    const std::filesystem::path dir = ScratchDir("unreadable");
    auto message = [](const std::filesystem::path& path) {
        try {
            ReadImage(path.string());
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("read");
    };
    EXPECT_EQ(message(dir / "nosuch.pic"),
              (dir / "nosuch.pic").string() + ": cannot read: No such file or directory");
    EXPECT_EQ(message(dir / "nosuch.png"),
              (dir / "nosuch.png").string() + ": cannot read: No such file or directory");
    std::ofstream(dir / "scene.sff") << "View\n0 0 10\n";
    EXPECT_EQ(message(dir / "scene.sff")
                  .rfind((dir / "scene.sff").string() + ": cannot read: not an image (", 0),
              0u)
        << message(dir / "scene.sff");
    std::ofstream(dir / "short.pic") << "ab";
    EXPECT_EQ(message(dir / "short.pic"),
              (dir / "short.pic").string() + ": cannot read: truncated PIC header");
    std::filesystem::remove_all(dir);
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
