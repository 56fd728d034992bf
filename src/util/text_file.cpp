#include "util/text_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace sfft {

namespace {

// Closes the descriptor it owns (not standard input's).
struct Descriptor {
    int fd;
    ~Descriptor() {
        if (fd > 0) close(fd);
    }
};

[[noreturn]] void CannotRead(const std::string& name, const FileLoc& loc,
                             const std::string& problem, int error) {
    if (loc.file().empty())
        throw InputError(FileLoc{name, 0}, problem + ": " + std::strerror(error));
    throw InputError(loc, problem + " (" + name + "): " + std::strerror(error));
}

}  // namespace

std::string SourceName(const std::string& path) {
    return path == "-" ? kStdinName : path;
}

SceneSource ReadSceneSource(const std::string& path, const std::string& what) {
    SceneSource source{SourceName(path), ReadTextFile(path, FileLoc{}, what), ""};
    if (path != "-") source.folder = std::filesystem::path(path).parent_path().string();
    return source;
}

int OpenForReading(const std::string& path) {
    const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
    struct stat info {};
    if (fd >= 0 && fstat(fd, &info) == 0 && S_ISDIR(info.st_mode)) {
        close(fd);
        errno = EISDIR;
        return -1;
    }
    return fd;
}

std::string ReadTextFile(const std::string& path, const FileLoc& loc, const std::string& what) {
    const bool stdinput = path == "-";
    const std::string name = SourceName(path);
    const Descriptor in{stdinput ? 0 : OpenForReading(path)};
    if (in.fd < 0) CannotRead(name, loc, "unable to open " + what, errno);
    // Standard input may be a folder too (OpenForReading refuses one given by name).
    struct stat info {};
    if (fstat(in.fd, &info) == 0 && S_ISDIR(info.st_mode))
        CannotRead(name, loc, "unable to open " + what, EISDIR);
    std::string text;
    constexpr size_t kChunk = 64 * 1024;
    if (S_ISREG(info.st_mode)) text.reserve(static_cast<size_t>(info.st_size) + kChunk);
    for (;;) {
        const size_t start = text.size();
        text.resize(start + kChunk);
        const ssize_t got = read(in.fd, &text[start], kChunk);
        if (got < 0 && errno == EINTR) {
            text.resize(start);
            continue;
        }
        if (got < 0) CannotRead(name, loc, "error reading " + what, errno);
        text.resize(start + static_cast<size_t>(got));
        if (got == 0) break;
        if (const void* nul = std::memchr(&text[start], '\0', static_cast<size_t>(got))) {
            const auto at = static_cast<const char*>(nul) - text.data();
            const int line = 1 + static_cast<int>(std::count(text.data(), text.data() + at, '\n'));
            throw InputError(FileLoc{name, line}, "a NUL byte: this is binary data, not a " + what);
        }
    }
    return text;
}

}  // namespace sfft
