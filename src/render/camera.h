// The reference's pinhole camera (sff.md §8): rays through pixel corners, half-angle view.
#pragma once

#include "geometry/ray.h"
#include "scene/scene.h"

namespace sfft {

class CameraModel {
public:
    CameraModel(const Camera& camera, int width, int height);

    // The eye ray through image-plane position (x, y) in corner units: x in [0, width]
    // from the left, y in [0, height] from the top.
    Ray RayThrough(double x, double y) const;

    double GazeDistance() const { return gazeDistance_; }
    // World size of a pixel's diagonal at the gaze distance.
    double PixelDistance() const { return pixelDistance_; }

private:
    Vec3 eye_, gaze_, screenX_, screenY_;
    double tanX_, tanY_, openingX_, openingY_;
    double gazeDistance_, pixelDistance_;
};

}  // namespace sfft
