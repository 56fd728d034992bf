#include "util/text_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace sfft {
namespace {

std::string ErrorOf(const std::string& path, const FileLoc& loc = FileLoc{}) {
    try {
        ReadTextFile(path, loc, "scene");
    } catch (const InputError& e) {
        return e.what();
    }
    return "read";
}

TEST(TextFile, ReadsWholeFiles) {
    const auto path = std::filesystem::temp_directory_path() /
                      ("sfftrace-text-" + std::to_string(getpid()) + ".sff");
    std::string text;
    for (int i = 0; i < 20000; ++i) text += "line " + std::to_string(i) + "\n";  // many chunks
    std::ofstream(path) << text;
    EXPECT_EQ(ReadTextFile(path.string(), FileLoc{}, "scene"), text);
    std::filesystem::remove(path);
}

// A NUL byte is binary data: refused at once, at its line, also from a device that never ends.
TEST(TextFile, BinaryDataIsNoScene) {
    const auto path = std::filesystem::temp_directory_path() /
                      ("sfftrace-binary-" + std::to_string(getpid()) + ".sff");
    std::ofstream(path, std::ios::binary) << std::string("View\n0 0 10\n\x89PNG\0\0", 18);
    EXPECT_EQ(ErrorOf(path.string()),
              path.string() + ":3: a NUL byte: this is binary data, not a scene");
    std::filesystem::remove(path);
    EXPECT_EQ(ErrorOf("/dev/zero"), "/dev/zero:1: a NUL byte: this is binary data, not a scene");
}

TEST(TextFile, OpenErrorsNameTheFileAndTheReason) {
    EXPECT_EQ(ErrorOf("/nonexistent/s.sff"),
              "/nonexistent/s.sff: unable to open scene: No such file or directory");
    const std::string dir = std::filesystem::temp_directory_path().string();
    EXPECT_EQ(ErrorOf(dir), dir + ": unable to open scene: Is a directory");
    // Named by a scene: the error is the scene's, at the line that names the file.
    EXPECT_EQ(ErrorOf("/nonexistent/p.dat", FileLoc{"s.sff", 12}),
              "s.sff:12: unable to open scene (/nonexistent/p.dat): No such file or directory");
}

// What the readers of SFF, SCN and NFF take from a scene's path.
TEST(TextFile, SceneSourcesKnowTheirNameAndFolder) {
    EXPECT_EQ(SourceName("-"), kStdinName);
    EXPECT_EQ(SourceName("a/b.sff"), "a/b.sff");
    const auto dir =
        std::filesystem::temp_directory_path() / ("sfftrace-source-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    const auto path = dir / "s.scn";
    std::ofstream(path) << "sphere 0 0 0 1\n";
    const SceneSource source = ReadSceneSource(path.string(), "SCN scene");
    EXPECT_EQ(source.name, path.string());
    EXPECT_EQ(source.text, "sphere 0 0 0 1\n");
    EXPECT_EQ(source.folder, dir.string());
    std::filesystem::remove_all(dir);
    try {
        ReadSceneSource((dir / "s.scn").string(), "SCN scene");
        ADD_FAILURE() << "read a removed file";
    } catch (const InputError& e) {
        EXPECT_EQ(
            std::string(e.what()),
            (dir / "s.scn").string() + ": unable to open SCN scene: No such file or directory");
    }
}

TEST(TextFile, ExcerptsStayShort) {
    EXPECT_EQ(Excerpt("abc"), "abc");
    EXPECT_EQ(Excerpt(std::string(1000000, '7')), std::string(40, '7') + "...");
    EXPECT_EQ(Excerpt(std::string("a\x01z", 3)), "a\\x01z");
    EXPECT_EQ(Excerpt("abcdef", 3), "abc...");
}

}  // namespace
}  // namespace sfft
