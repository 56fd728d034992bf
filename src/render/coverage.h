// Where on the image eye rays can meet anything: the screen rectangles of the top-level
// primitives' bounding boxes, kept as tiles of pixel corners. The corner rays outside them are
// background without being traced, which is most of the image in scenes of a few objects.
#pragma once

#include <vector>

#include "render/camera.h"
#include "render/render_scene.h"

namespace sfft {

class EyeCoverage {
  public:
    // For a width x height image. With an aperture (eye rays leave from all over the lens),
    // a primitive around the eye plane, or more primitives than are worth projecting, every
    // corner counts as covered.
    EyeCoverage(const RenderScene& scene, const CameraModel& camera, int width, int height);

    // Whether the eye ray through corner (x, y), 0 <= x <= width, 0 <= y <= height, or any
    // ray within a pixel of it (jitter), may hit a primitive.
    bool MayHit(int x, int y) const {
        return everything_ || tiles_[static_cast<size_t>(y >> kTileShift) * tilesX_ +
                                     static_cast<size_t>(x >> kTileShift)];
    }

    // Whether any corner of row y, 0 <= y <= height, may hit a primitive.
    bool RowMayHit(int y) const {
        return everything_ || rowTiles_[static_cast<size_t>(y >> kTileShift)];
    }

    // How many corners of a row, from corner x on in the direction `step` (+1 or -1), share
    // x's tile and so MayHit's answer (the row's ends aside).
    static int SameTileCount(int x, int step) {
        return step > 0 ? (x | kTileMask) - x + 1 : (x & kTileMask) + 1;
    }

  private:
    static constexpr int kTileShift = 3;  // tiles of 8 x 8 corners
    static constexpr int kTileMask = (1 << kTileShift) - 1;
    bool everything_ = true;
    int tilesX_ = 0;
    std::vector<char> tiles_;
    std::vector<char> rowTiles_;  // whether each row of tiles has a covered one
};

}  // namespace sfft
