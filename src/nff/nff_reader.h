// The NFF reader: Eric Haines' Neutral File Format read straight into the scene description,
// mapped onto the SFF model exactly as the SPD's RTrace writer maps it (docs: nff.md), so that
// X.nff gives the same Scene as the X.sff the SPD writes for the same scene.
#pragma once

#include <string>

#include "scene/scene.h"
#include "util/error.h"

namespace sfft {

// Reads an NFF file; "-" reads standard input.
Scene ReadNffFile(const std::string& path, Warnings* warnings);

// Reads NFF text already in memory; `name` is the file name that messages show.
Scene ReadNffText(const std::string& name, std::string text, Warnings* warnings);

// True when the text starts like an NFF scene (its first entity, after comments), for files
// without a known extension.
bool LooksLikeNff(const std::string& text);

}  // namespace sfft
