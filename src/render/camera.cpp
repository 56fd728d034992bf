#include "render/camera.h"

#include <cmath>

#include "util/roundoff.h"

namespace sfft {

namespace {

void Frame(const Vec3& eye, const Vec3& look, const Vec3& up, Vec3* gaze, Vec3* screenX,
           Vec3* screenY, double* distance) {
    const Vec3 g = look - eye;
    *distance = glm::length(g);
    *gaze = g / *distance;
    *screenX = glm::normalize(glm::cross(*gaze, up));
    *screenY = glm::cross(*gaze, *screenX);  // points down the image
}

}  // namespace

CameraModel::CameraModel(const Camera& camera, int width, int height, const Lens& lens) {
    const Vec3 up = glm::normalize(camera.up);
    eye_ = camera.eye;
    Frame(eye_, camera.look, up, &gaze_, &screenX_, &screenY_, &gazeDistance_);
    if (lens.eye != StereoEye::None) {
        const double separation =
            lens.separation < -kRoundoff ? gazeDistance_ * -lens.separation : lens.separation;
        eye_ += (lens.eye == StereoEye::Left ? -0.5 : 0.5) * separation * screenX_;
        if (glm::length(camera.look - eye_) < kRoundoff)
            throw InputError(camera.loc, "the stereo eye lands on the LOOK POINT");
        Frame(eye_, camera.look, up, &gaze_, &screenX_, &screenY_, &gazeDistance_);
        if (UpAlongGaze(gaze_, up))
            throw InputError(
                camera.loc,
                "bad UP VECTOR for the stereo eye: within 5 degrees of its view direction");
    }
    if (lens.focalDistance > kRoundoff) gazeDistance_ = lens.focalDistance;
    tanX_ = std::tan(camera.halfAngleX * M_PI / 180.0);
    tanY_ = std::tan(camera.halfAngleY * M_PI / 180.0);
    openingX_ = 2.0 / width * tanX_;
    openingY_ = 2.0 / height * tanY_;
    const double kx = gazeDistance_ * openingX_, ky = gazeDistance_ * openingY_;
    pixelDistance_ = glm::length(kx * screenX_ + ky * screenY_);
    // The lens spans the aperture times the whole view window at the focal distance.
    aperture_ = lens.aperture;
    lensX_ = kx * width * screenX_;
    lensY_ = ky * height * screenY_;
}

Ray CameraModel::RayThrough(double x, double y, Rng& rng) const {
    const double kx = x * openingX_ - tanX_;
    const double ky = y * openingY_ - tanY_;
    const Vec3 dir = glm::normalize(kx * screenX_ + ky * screenY_ + gaze_);
    if (!HasAperture()) return {eye_, dir};
    // The reference's lens point: x uniform, then y uniform within the circle's height at x.
    const double u = 2.0 * rng.Uniform() - 1.0;
    const double v = std::sqrt(1.0 - u * u) * (2.0 * rng.Uniform() - 1.0);
    const Vec3 offset = aperture_ * (u * lensX_ + v * lensY_);
    return {eye_ + offset, glm::normalize(gazeDistance_ * dir - offset)};
}

bool CameraModel::Project(const Vec3& p, double* x, double* y) const {
    const Vec3 v = p - eye_;
    const double depth = glm::dot(v, gaze_);
    if (!(depth > 0.0)) return false;
    *x = (glm::dot(v, screenX_) / depth + tanX_) / openingX_;
    *y = (glm::dot(v, screenY_) / depth + tanY_) / openingY_;
    return true;
}

}  // namespace sfft
