// Moves a finished temporary file onto its final name, replacing what is there.
#pragma once

#include <filesystem>
#include <system_error>

namespace sfft {

// Renames `from` to `to`. An existing regular file at `to` is removed first: renaming over
// it makes ext4 (auto_da_alloc) start writing `from` back to disk at once, 1.4 ms of a
// 3 MB image on the development machine, where removing it costs 0.3 ms. For that moment the
// path names no file; it never names a partial one.
std::error_code ReplaceFile(const std::filesystem::path& from, const std::filesystem::path& to);

}  // namespace sfft
