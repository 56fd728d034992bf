#include "render/camera.h"

#include <cmath>

namespace sfft {

CameraModel::CameraModel(const Camera& camera, int width, int height) {
    eye_ = camera.eye;
    const Vec3 gaze = camera.look - camera.eye;
    gazeDistance_ = glm::length(gaze);
    gaze_ = gaze / gazeDistance_;
    const Vec3 up = glm::normalize(camera.up);
    screenX_ = glm::normalize(glm::cross(gaze_, up));
    screenY_ = glm::cross(gaze_, screenX_);  // points down the image
    tanX_ = std::tan(camera.halfAngleX * M_PI / 180.0);
    tanY_ = std::tan(camera.halfAngleY * M_PI / 180.0);
    openingX_ = 2.0 / width * tanX_;
    openingY_ = 2.0 / height * tanY_;
    const double kx = gazeDistance_ * openingX_, ky = gazeDistance_ * openingY_;
    pixelDistance_ = glm::length(kx * screenX_ + ky * screenY_);
}

Ray CameraModel::RayThrough(double x, double y) const {
    const double kx = x * openingX_ - tanX_;
    const double ky = y * openingY_ - tanY_;
    return {eye_, glm::normalize(kx * screenX_ + ky * screenY_ + gaze_)};
}

}  // namespace sfft
