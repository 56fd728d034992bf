#include <gtest/gtest.h>

#include <cmath>

#include "render/camera.h"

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
    const Ray centre = cam.RayThrough(100, 50);
    EXPECT_NEAR(centre.dir.z, -1.0, 1e-15);
    // x = 0 is the left edge: tan 45 to the left; y = 0 is the top: tan 30 upwards.
    const Ray corner = cam.RayThrough(0, 0);
    EXPECT_NEAR(corner.dir.x / -corner.dir.z, -1.0, 1e-12);
    EXPECT_NEAR(corner.dir.y / -corner.dir.z, std::tan(M_PI / 6), 1e-12);
    EXPECT_DOUBLE_EQ(cam.GazeDistance(), 10.0);
    const double kx = 10.0 * 2.0 / 200, ky = 10.0 * 2.0 / 100 * std::tan(M_PI / 6);
    EXPECT_NEAR(cam.PixelDistance(), std::hypot(kx, ky), 1e-12);
}

}  // namespace
}  // namespace sfft
