// What a file given as a scene is when it is none: an image, a POV-Ray scene, an executable.
#pragma once

#include <string>

namespace sfft {

// "a PNG image", "a POV-Ray scene", ... for a file whose first bytes say it is something
// sfftrace does not read as a scene; empty when they do not (or the file cannot be read).
std::string ForeignFileKind(const std::string& path);

}  // namespace sfft
