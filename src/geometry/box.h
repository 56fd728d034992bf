// Axis-aligned boxes (SFF object 2, "parallelipiped"): centre and half-sizes.
#pragma once

#include "geometry/ray.h"

namespace sfft {

struct Box {
    Vec3 center;
    Vec3 halfSize;
};

Bounds3 BoxBounds(const Box& b);
// Entry and exit of the line through the box (slab method), or none.
Roots BoxRoots(const Box& b, const Ray& ray);
// NearestRoot(BoxRoots(b, ray), ...) for `count` rays at once, hit[i] and t[i] for queries[i],
// four at a time in vector lanes with the same roundings (as ConeNearestRoots).
void BoxNearestRoots(const Box& b, int count, const RootQuery* queries, bool* hit, double* t);
// The outward normal of the face nearest to p.
Vec3 BoxNormal(const Box& b, const Vec3& p);

}  // namespace sfft
