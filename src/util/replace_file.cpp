#include "util/replace_file.h"

#include <signal.h>
#include <unistd.h>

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

std::atomic<const char*> watched[8];

extern "C" void RemoveWatchedAndDie(int sig) {
    for (auto& slot : watched)
        if (const char* path = slot.load()) unlink(path);  // async-signal-safe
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

}  // namespace

WatchedTemporary::WatchedTemporary(std::string path) : path_(std::move(path)) {
    InstallHandlersOnce();
    for (auto& slot : watched) {
        const char* empty = nullptr;
        if (slot.compare_exchange_strong(empty, path_.c_str())) {
            slot_ = &slot;
            break;
        }
    }
}

WatchedTemporary::~WatchedTemporary() {
    if (slot_) slot_->store(nullptr);
}

}  // namespace sfft
