// The SCN reader: RTrace's scene language (scn.md), read into the same Scene that the SFF reader
// builds from scn2sff 1.6.4's output for the same file.
#pragma once

#include <string>

#include "scene/scene.h"
#include "util/error.h"

namespace sfft {

// Reads an SCN file; "-" reads standard input. Data files are looked up beside the scene.
Scene ReadScnFile(const std::string& path, Warnings* warnings);

// Reads SCN text already in memory; `baseDir` is where relative data files are looked up first.
// Errors are InputErrors naming `name` and the line, with "col N: " leading the message.
Scene ReadScnText(const std::string& name, std::string text, const std::string& baseDir,
                  Warnings* warnings);

}  // namespace sfft
