// What a file given as a scene is when it is none: an image, a POV-Ray scene, an executable.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace sfft {

// "a PNG image", "a POV-Ray scene", ... for a file whose first bytes say it is something
// sfftrace does not read as a scene; empty when they do not (or the file cannot be read).
std::string ForeignFileKind(const std::string& path);

// How many of a file's first bytes say what it is.
constexpr size_t kForeignHeadBytes = 4096;

// The same for a file's first kForeignHeadBytes bytes (all of a shorter one) and its size, as
// read already (standard input).
std::string ForeignKind(std::string_view head, long long size);

}  // namespace sfft
