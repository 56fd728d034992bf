// The X11 colour names SCN accepts (scn.md §3), with their values as scn2sff prints them.
#pragma once

#include <string>
#include <vector>

#include "scene/scene.h"

namespace sfft {

struct ScnColor {
    const char* name;
    Rgb value;
};

const std::vector<ScnColor>& ScnColorTable();

}  // namespace sfft
