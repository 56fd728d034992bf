#include "util/staged_files.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "util/error.h"

namespace sfft {

std::error_code ReplaceFile(const std::filesystem::path& from, const std::filesystem::path& to) {
    namespace fs = std::filesystem;
    std::error_code ec;
    // A failed removal leaves the rename to replace the file (or to report why it cannot).
    if (fs::is_regular_file(fs::symlink_status(to, ec))) fs::remove(to, ec);
    fs::rename(from, to, ec);
    return ec;
}

namespace {

// The watched paths: a list that only grows, its slots reused, so the signal handler walks it
// without locks while threads add and clear slots (a movie stages one file per frame).
struct WatchSlot {
    std::atomic<const char*> path{nullptr};
    WatchSlot* next = nullptr;
};
std::atomic<WatchSlot*> watchList{nullptr};

extern "C" void RemoveWatchedAndDie(int sig) {
    for (WatchSlot* slot = watchList.load(); slot; slot = slot->next)
        if (const char* path = slot->path.load()) unlink(path);  // async-signal-safe
    signal(sig, SIG_DFL);
    raise(sig);
}

void InstallHandlersOnce() {
    static const bool installed = [] {
        for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
            struct sigaction old {};
            if (sigaction(sig, nullptr, &old) != 0 || old.sa_handler != SIG_DFL) continue;
            struct sigaction action {};
            action.sa_handler = RemoveWatchedAndDie;
            sigemptyset(&action.sa_mask);
            sigaction(sig, &action, nullptr);
        }
        return true;
    }();
    (void)installed;
}

std::atomic<const char*>* Watch(const char* path) {
    for (WatchSlot* slot = watchList.load(); slot; slot = slot->next) {
        const char* empty = nullptr;
        if (slot->path.compare_exchange_strong(empty, path)) return &slot->path;
    }
    auto* slot = new WatchSlot;  // never freed: the handler may walk it at any moment
    slot->path.store(path);
    slot->next = watchList.load();
    while (!watchList.compare_exchange_weak(slot->next, slot)) {
    }
    return &slot->path;
}

}  // namespace

WatchedTemporary::WatchedTemporary(std::string path) : path_(std::move(path)) {
    InstallHandlersOnce();
    slot_ = Watch(path_.c_str());
}

WatchedTemporary::~WatchedTemporary() {
    slot_->store(nullptr);
}

void CheckWritable(const std::string& target) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status status = fs::status(target, ec);
    if (fs::is_directory(status))
        throw OutputError::CannotWrite(target,
                                       std::make_error_code(std::errc::is_a_directory).message());
    // The finished file is renamed onto its target: a device, FIFO or socket there would be
    // replaced by a regular file, not written to.
    if (fs::exists(status) && !fs::is_regular_file(status))
        throw OutputError::CannotWrite(target,
                                       std::string("it is ") +
                                           (fs::is_character_file(status) ? "a character device"
                                            : fs::is_block_file(status)   ? "a block device"
                                            : fs::is_fifo(status)         ? "a FIFO"
                                            : fs::is_socket(status)       ? "a socket"
                                                                          : "no regular file") +
                                           ", not a regular file");
    const fs::path folder = fs::path(target).parent_path();
    const std::string dir = folder.empty() ? "." : folder.string();
    if (access(dir.c_str(), W_OK | X_OK) != 0)
        throw OutputError::CannotWrite(target, std::strerror(errno));
}

StagedFiles::~StagedFiles() {
    for (const File& file : files_) {
        std::error_code ec;
        std::filesystem::remove(file.temp->path(), ec);
    }
}

std::string StagedFiles::Stage(const std::string& target) {
    namespace fs = std::filesystem;
    const fs::path path(target);
    if (!targets_.insert(target).second) throw OutputError(target + ": written twice by one run");
    const std::string hidden = ".sfftrace-tmp-" + std::to_string(getpid()) + "-" +
                               std::to_string(files_.size()) + "-" + path.filename().string();
    files_.push_back(
        {target, std::make_unique<WatchedTemporary>((path.parent_path() / hidden).string())});
    return files_.back().temp->path();
}

void StagedFiles::Commit() {
    // A folder in a target's place is the one failure a rename can meet that writing the
    // temporary beside it did not: refuse before any file moves.
    for (const File& file : files_) CheckWritable(file.target);
    for (size_t done = 0; done < files_.size(); ++done) {
        const std::error_code ec = ReplaceFile(files_[done].temp->path(), files_[done].target);
        if (ec) {
            const OutputError error = OutputError::CannotWrite(files_[done].target, ec.message());
            files_.erase(files_.begin(), files_.begin() + static_cast<long>(done));
            throw error;
        }
    }
    files_.clear();
}

}  // namespace sfft
