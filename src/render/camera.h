// The reference's camera (sff.md §8): rays through pixel corners of a half-angle view, with
// optional depth of field (P, F) and stereo eyes (v, E).
#pragma once

#include "geometry/ray.h"
#include "render/rng.h"
#include "scene/scene.h"
#include "util/roundoff.h"

namespace sfft {

enum class StereoEye { None = 0, Left = 1, Right = 2 };

struct Lens {
    double focalDistance = 0.0;  // F; 0 = the gaze distance
    double aperture = 0.0;       // P, as a fraction of the view window; 0 = pinhole
    StereoEye eye = StereoEye::None;
    double separation = 0.0;  // E; negative = a fraction of the gaze distance
};

class CameraModel {
  public:
    // Throws InputError when the stereo eye lands on the look point or too close to the up
    // vector's direction.
    CameraModel(const Camera& camera, int width, int height, const Lens& lens = {});

    // The eye ray through image-plane position (x, y) in corner units: x in [0, width]
    // from the left, y in [0, height] from the top. With an aperture it draws from `rng`.
    Ray RayThrough(double x, double y, Rng& rng) const;

    // The image-plane position, in the same units, whose eye ray passes through p (without an
    // aperture); false for a point not in front of the eye, which no eye ray reaches.
    bool Project(const Vec3& p, double* x, double* y) const;

    bool HasAperture() const { return aperture_ > kRoundoff; }
    // The distance the reference attenuates by: the focal distance.
    double GazeDistance() const { return gazeDistance_; }
    // World size of a pixel's diagonal at that distance.
    double PixelDistance() const { return pixelDistance_; }

  private:
    Vec3 eye_, gaze_, screenX_, screenY_, lensX_, lensY_;
    double tanX_, tanY_, openingX_, openingY_;
    double gazeDistance_, pixelDistance_, aperture_;
};

}  // namespace sfft
