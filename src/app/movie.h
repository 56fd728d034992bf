// rtrace's movie mode (Me Ml Mu Ma M+): files with one eye point, look point, up vector or
// "H V" view angles per line give the camera of each frame.
#pragma once

#include <string>
#include <vector>

#include "scene/scene.h"

namespace sfft {

struct MovieFiles {
    std::string eye, look, up, angles;  // empty: not given
    int maxFrames = 50;                 // M+
    bool maxFramesGiven = false;
    // --frames A-B: only frames A to B (counted from 1, as the whole movie counts them).
    int firstFrame = 1, lastFrame = 0;  // lastFrame 0: to the end

    bool Active() const { return !eye.empty() || !look.empty() || !up.empty() || !angles.empty(); }
};

// One camera per frame: as many frames as the longest file has lines (at most maxFrames); a
// frame missing from a shorter file keeps the value of the frame before it, as in rtrace.
// Throws InputError with file:line for malformed lines.
std::vector<Camera> ReadMovieCameras(const MovieFiles& files, const Camera& scene);

}  // namespace sfft
