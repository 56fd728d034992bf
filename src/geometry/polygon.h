// Planar polygons (SFF object 5): n-gons, convex or concave, rendered as triangles. The
// triangulation reproduces the reference's even-odd inside test for simple polygons.
#pragma once

#include <array>
#include <vector>

#include "geometry/ray.h"

namespace sfft {

// The reference's polygon normal: (v1 - v0) x (v2 - v0), normalised. When the first three
// vertices are collinear, Newell's normal of the whole outline, oriented the same way.
// Returns a zero vector for a polygon with no area.
Vec3 PolygonNormal(const std::vector<Vec3>& outline);

// Splits a polygon into triangles (indices into `outline`) by ear clipping in the plane of its
// dominant normal axis. Repeated and collinear vertices are dropped first. Returns false when
// the outline crosses itself (no triangulation without overlaps exists).
bool TriangulatePolygon(const std::vector<Vec3>& outline, const Vec3& normal,
                        std::vector<std::array<int, 3>>* triangles);

// True when the three points span no area (repeated or collinear vertices).
bool IsDegenerateTriangle(const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace sfft
