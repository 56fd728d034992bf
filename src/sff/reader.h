// The SFF reader: the positional grammar of sff.md §7 exactly as the reference reads it, with
// every range check of the reference and errors that name the file and line.
#pragma once

#include <string>

#include "scene/scene.h"
#include "util/error.h"

namespace sfft {

enum class TextureMode {
    Auto,     // inline records (64) and a Textures section when one follows the objects
    None,     // rtrace t0: textures are skipped
    Inline,   // rtrace t1: only records 64
    Section,  // rtrace t2: only a Textures section, which must be present
};

struct ReaderOptions {
    TextureMode textures = TextureMode::Auto;
    // Typing mistakes that rtrace's fscanf reads on through are errors at the line that holds
    // them (the default of sfftrace's own options): a number glued to another ("1.2.3", read
    // by rtrace as two, with a warning here otherwise), and a polygon whose vertex count runs
    // past the indices on its line (rtrace takes the next line's numbers).
    bool strict = false;
};

// Reads a scene file; "-" reads standard input. Data files named in the scene are looked up
// beside the scene file, then in the working directory.
Scene ReadSffFile(const std::string& path, const ReaderOptions& options, Warnings* warnings);

// Reads scene text already in memory; `baseDir` is where relative data files are looked up
// first (empty: the working directory only).
Scene ReadSffText(const std::string& name, std::string text, const std::string& baseDir,
                  const ReaderOptions& options, Warnings* warnings);

}  // namespace sfft
