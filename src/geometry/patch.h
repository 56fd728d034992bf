// Bicubic patches (SFF object 3): a Coons patch blended from four Catmull-Rom boundary curves
// (sff.md §12), held in its exact bicubic Bezier form.
#pragma once

#include <array>
#include <vector>

#include "geometry/ray.h"

namespace sfft {

struct Patch {
    // Bezier control net, net[4 * j + i]: i runs along u, j along v. Row j = 0 is the boundary
    // v = 0 through SFF points 3-6, column i = 0 the boundary u = 0 through points 1, 4, 8, 11.
    std::array<Vec3, 16> net;
};

// `points` are the 12 SFF points in the order of the index line (0-based: points[k] is the
// SFF position k + 1).
Patch MakePatch(const std::array<Vec3, 12>& points);

Vec3 PatchPoint(const Patch& p, double u, double v);
void PatchDerivatives(const Patch& p, double u, double v, Vec3* dpdu, Vec3* dpdv);
// normalize(dS/du x dS/dv), the reference's orientation.
Vec3 PatchNormal(const Patch& p, double u, double v);
// The same from given partials (e.g. from another evaluator). Where they are parallel or vanish
// (a collapsed edge or corner), the limit normal from just inside the patch; zero only for a
// patch without area there.
Vec3 PatchNormalFromPartials(const Patch& p, double u, double v, const Vec3& dpdu,
                             const Vec3& dpdv);

// Box of the control net, which contains the surface (convex hull property), padded by kRoundoff
// of its largest coordinate for other evaluators' rounding.
Bounds3 PatchBounds(const Patch& p);

struct PatchHit {
    double t, u, v;
    Vec3 normal;  // PatchNormal(u, v)
};

// The nearest hit with tMin < t < tMax, or false; thread-safe. Transversal hits are exact to
// rounding. (u, v) lies in [0, 1]^2: roots up to 1e-10 outside it are clamped onto the edge,
// so a ray through an edge shared with a neighbour hits at least one of the two. A ray that
// only touches the surface (tangent to within rounding) may or may not hit. When the ray
// starts on this patch at `from` (a hit on it), the start point itself is not reported,
// whatever tMin is, nor any hit nearer than 1e-5 of the patch's size (along which a tangent
// ray stays within rounding of the surface).
bool IntersectPatch(const Patch& p, const Ray& ray, double tMin, double tMax, PatchHit* hit,
                    const PatchHit* from = nullptr);
// Every hit with tMin < t < tMax, sorted by t (for CSG); a touch counts once. A ray lying in
// the surface has infinitely many: it gets a sample of them.
std::vector<PatchHit> IntersectPatchAll(const Patch& p, const Ray& ray, double tMin, double tMax,
                                        const PatchHit* from = nullptr);

}  // namespace sfft
