#include "util/replace_file.h"

namespace sfft {

std::error_code ReplaceFile(const std::filesystem::path& from, const std::filesystem::path& to) {
    namespace fs = std::filesystem;
    std::error_code ec;
    // A failed removal leaves the rename to replace the file (or to report why it cannot).
    if (fs::is_regular_file(fs::symlink_status(to, ec))) fs::remove(to, ec);
    fs::rename(from, to, ec);
    return ec;
}

}  // namespace sfft
