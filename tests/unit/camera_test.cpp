#include "render/camera.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sfft {
namespace {

TEST(Camera, CornerRaysSpanTheHalfAngles) {
    Camera c;
    c.eye = Vec3(0, 0, 0);
    c.look = Vec3(0, 0, -10);
    c.up = Vec3(0, 1, 0);
    c.halfAngleX = 45.0;
    c.halfAngleY = 30.0;
    const CameraModel cam(c, 200, 100);
    Rng rng(1);
    const Ray centre = cam.RayThrough(100, 50, rng);
    EXPECT_NEAR(centre.dir.z, -1.0, 1e-15);
    // x = 0 is the left edge: tan 45 to the left; y = 0 is the top: tan 30 upwards.
    const Ray corner = cam.RayThrough(0, 0, rng);
    EXPECT_NEAR(corner.dir.x / -corner.dir.z, -1.0, 1e-12);
    EXPECT_NEAR(corner.dir.y / -corner.dir.z, std::tan(M_PI / 6), 1e-12);
    EXPECT_DOUBLE_EQ(cam.GazeDistance(), 10.0);
    const double kx = 10.0 * 2.0 / 200, ky = 10.0 * 2.0 / 100 * std::tan(M_PI / 6);
    EXPECT_NEAR(cam.PixelDistance(), std::hypot(kx, ky), 1e-12);
}

TEST(Camera, ProjectFindsThePositionWhoseRayPassesThroughAPoint) {
    Camera c;
    c.eye = Vec3(1, 2, 3);
    c.look = Vec3(-4, 0.5, -7);
    c.up = Vec3(0.1, 1, 0);
    c.halfAngleX = 40.0;
    c.halfAngleY = 25.0;
    const CameraModel cam(c, 320, 200);
    Rng rng(3);
    for (int i = 0; i < 100; ++i) {
        const double x = 400.0 * rng.Uniform() - 40.0, y = 260.0 * rng.Uniform() - 30.0;
        const Ray ray = cam.RayThrough(x, y, rng);
        double px, py;
        ASSERT_TRUE(cam.Project(ray.org + (0.5 + 100.0 * rng.Uniform()) * ray.dir, &px, &py));
        EXPECT_NEAR(px, x, 1e-9);
        EXPECT_NEAR(py, y, 1e-9);
        EXPECT_FALSE(cam.Project(ray.org - 2.0 * ray.dir, &px, &py));  // behind the eye
    }
}

TEST(Camera, FocalDistanceSetsAttenuationAndApertureKeepsTheFocalPlane) {
    Camera c;
    c.eye = Vec3(0, 0, 0);
    c.look = Vec3(0, 0, -10);
    Lens lens;
    lens.focalDistance = 6.0;
    lens.aperture = 0.05;
    const CameraModel cam(c, 100, 100, lens);
    EXPECT_DOUBLE_EQ(cam.GazeDistance(), 6.0);
    Rng rng(3);
    const CameraModel pinhole(c, 100, 100);
    const Ray sharp = pinhole.RayThrough(30, 70, rng);
    const Vec3 focus = sharp.org + 6.0 * sharp.dir;
    for (int i = 0; i < 100; ++i) {
        const Ray r = cam.RayThrough(30, 70, rng);
        // Every lens ray passes through the same point of the focal plane.
        const Vec3 toFocus = focus - r.org;
        EXPECT_NEAR(glm::length(glm::cross(toFocus, r.dir)), 0.0, 1e-9);
        EXPECT_LE(glm::length(r.org), 0.05 * 6.0 * 2.0 * std::sqrt(2.0) + 1e-9);
    }
}

TEST(Camera, StereoEyesSitHalfTheSeparationAside) {
    Camera c;
    c.eye = Vec3(0, 0, 0);
    c.look = Vec3(0, 0, -10);
    Lens lens;
    lens.eye = StereoEye::Left;
    lens.separation = -0.1;  // a tenth of the gaze distance
    Rng rng(1);
    const Ray left = CameraModel(c, 64, 64, lens).RayThrough(32, 32, rng);
    EXPECT_NEAR(left.org.x, -0.5, 1e-12);
    lens.eye = StereoEye::Right;
    lens.separation = 0.4;
    const Ray right = CameraModel(c, 64, 64, lens).RayThrough(32, 32, rng);
    EXPECT_NEAR(right.org.x, 0.2, 1e-12);
    // Both still look at the look point.
    EXPECT_NEAR(glm::length(glm::cross(c.look - right.org, right.dir)), 0.0, 1e-9);
}

}  // namespace
}  // namespace sfft
