// Finished temporary files moved onto their final names, and unfinished ones removed when a
// signal ends the process.
#pragma once

#include <atomic>
#include <filesystem>
#include <string>
#include <system_error>

namespace sfft {

// Renames `from` to `to`. An existing regular file at `to` is removed first: renaming over
// it makes ext4 (auto_da_alloc) start writing `from` back to disk at once, 1.4 ms of a
// 3 MB image on the development machine, where removing it costs 0.3 ms. For that moment the
// path names no file; it never names a partial one.
std::error_code ReplaceFile(const std::filesystem::path& from, const std::filesystem::path& to);

// While it lives, the temporary file at `path` is removed if SIGINT, SIGTERM or SIGHUP ends
// the process (a PIC written as the render goes stays open for the whole render). The owner
// renames or removes the file itself otherwise. Signals that were ignored stay ignored; at most
// eight files are watched at once (the rest are not).
class WatchedTemporary {
  public:
    explicit WatchedTemporary(std::string path);
    ~WatchedTemporary();
    WatchedTemporary(const WatchedTemporary&) = delete;
    WatchedTemporary& operator=(const WatchedTemporary&) = delete;

  private:
    std::string path_;
    std::atomic<const char*>* slot_ = nullptr;
};

}  // namespace sfft
