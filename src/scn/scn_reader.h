// The SCN reader: RTrace's scene language (scn.md), read into the same Scene that the SFF reader
// builds from scn2sff 1.6.4's output for the same file.
#pragma once

#include <string>

#include "scene/scene.h"
#include "scn/scn_preprocess.h"
#include "util/error.h"

namespace sfft {

// Reads an SCN file; "-" reads standard input. Data files are looked up beside the scene. With
// a preprocessor (options, or automatically when the file has #define / #include / #if... lines)
// the preprocessor reads the file, and errors name the file and line its line markers give.
Scene ReadScnFile(const std::string& path, Warnings* warnings, const ScnOptions& options = {});

// Reads SCN text already in memory; `baseDir` is where relative data files are looked up first.
// Errors are InputErrors naming `name` and the line, with "col N: " leading the message. A
// preprocessor reads the text on its standard input (it finds included files from the working
// directory).
Scene ReadScnText(const std::string& name, std::string text, const std::string& baseDir,
                  Warnings* warnings, const ScnOptions& options = {});

}  // namespace sfft
