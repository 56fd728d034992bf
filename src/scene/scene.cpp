#include "scene/scene.h"

#include <cmath>

#include "scene/sff_schema.h"

namespace sfft {

bool UpAlongGaze(const Vec3& unitGaze, const Vec3& unitUp) {
    return std::fabs(glm::dot(unitGaze, unitUp)) > std::cos(5.0 * M_PI / 180.0);
}

ViewFault FindViewFault(const Vec3& eye, const Vec3& look, const Vec3& up) {
    const Vec3 gaze = look - eye;
    if (glm::length(gaze) < sff::kRoundoff) return ViewFault::EyeAtLook;
    if (glm::length(up) < sff::kRoundoff) return ViewFault::NoUp;
    if (UpAlongGaze(glm::normalize(gaze), glm::normalize(up))) return ViewFault::UpAlongGaze;
    return ViewFault::None;
}

void CheckView(const Camera& camera, const FileLoc& upLoc) {
    switch (FindViewFault(camera.eye, camera.look, camera.up)) {
        case ViewFault::None:
            return;
        case ViewFault::EyeAtLook:
            throw InputError(camera.loc, "EYE POINT equal to LOOK POINT");
        case ViewFault::NoUp:
            throw InputError(upLoc, "no UP VECTOR (it is zero)");
        case ViewFault::UpAlongGaze:
            throw InputError(upLoc, "bad UP VECTOR: it is within 5 degrees of the view direction");
    }
}

}  // namespace sfft
