// Output files that land together or not at all: each is written under a temporary name beside
// its target, and the temporaries are renamed onto their targets only once every one is
// complete; unfinished ones are removed, also when a signal ends the process.
#pragma once

#include <atomic>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <unordered_set>
#include <vector>

namespace sfft {

// Renames `from` to `to`. An existing regular file at `to` is removed first: renaming over
// it makes ext4 (auto_da_alloc) start writing `from` back to disk at once, where removing it
// costs a fraction of that. For that moment the path names no file; it never names a partial
// one.
std::error_code ReplaceFile(const std::filesystem::path& from, const std::filesystem::path& to);

// While it lives, the temporary file at `path` is removed if SIGINT, SIGTERM or SIGHUP ends
// the process (a PIC written as the render goes stays open for the whole render). The owner
// renames or removes the file itself otherwise. Signals that were ignored stay ignored.
class WatchedTemporary {
  public:
    explicit WatchedTemporary(std::string path);
    ~WatchedTemporary();
    WatchedTemporary(const WatchedTemporary&) = delete;
    WatchedTemporary& operator=(const WatchedTemporary&) = delete;

    const std::string& path() const { return path_; }

  private:
    std::string path_;
    std::atomic<const char*>* slot_ = nullptr;
};

// Throws OutputError ("PATH: cannot write: REASON") when a file cannot be written at `target`
// because its folder is missing or not writable, or a folder, device, FIFO or socket stands in
// its place (which the rename of the finished file would replace): checked before a render, so
// a typing mistake costs no render time.
void CheckWritable(const std::string& target);

// The files of one run. Stage names the temporary file to write for a target; Commit moves
// every staged file onto its target once all are written. Whatever was not committed is
// removed by the destructor, so an error anywhere leaves none of the run's files behind.
class StagedFiles {
  public:
    StagedFiles() = default;
    ~StagedFiles();
    StagedFiles(const StagedFiles&) = delete;
    StagedFiles& operator=(const StagedFiles&) = delete;

    // A new hidden name beside `target`, with its extension (image writers choose their format
    // by it) and this process's id. Throws OutputError when the run already writes `target`.
    std::string Stage(const std::string& target);
    // Renames the staged files onto their targets, in the order staged. Throws OutputError
    // naming the first target that cannot be replaced; the temporaries left are removed.
    void Commit();

  private:
    struct File {
        std::string target;
        std::unique_ptr<WatchedTemporary> temp;
    };
    std::vector<File> files_;
    std::unordered_set<std::string> targets_;
};

}  // namespace sfft
