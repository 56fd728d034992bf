#include "render/compatibility.h"

#include <cmath>

namespace sfft {

// The reference's inside test drops the normal's largest axis, and z on ties; a polygon
// parallel to the z axis at exactly 45 degrees to x and y (|nx| = |ny|, nz = 0) then projects
// onto a line.
bool CompatibilityPolicy::HidesPolygon(const Vec3& n) const {
    if (!rtraceDefects) return false;
    const double ax = std::abs(n.x), ay = std::abs(n.y), az = std::abs(n.z);
    const bool dropsX = ax > ay && ax > az, dropsY = ay > ax && ay > az;
    return !dropsX && !dropsY && n.z == 0.0;
}

}  // namespace sfft
