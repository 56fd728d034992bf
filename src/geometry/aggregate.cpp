#include "geometry/aggregate.h"

#include <algorithm>

namespace sfft {

void Aggregate::IntersectCoherent(const TraceRay* rays, int count, Hit* hits, bool* found) const {
    for (int i = 0; i < count; ++i) found[i] = Intersect(rays[i], &hits[i]);
}

void Aggregate::OccludedCoherent(const TraceRay* rays, int count, OcclusionResult* results) const {
    for (int i = 0; i < count; ++i) {
        int occluder = -1;
        results[i].blocked = Occluded(rays[i], &occluder);
        results[i].occluder = occluder;
    }
}

bool BruteForceAggregate::Intersect(const TraceRay& q, Hit* hit) const {
    double nearest = q.tMax;  // what later hits must come before (TieTolerance aside)
    bool found = false;
    for (int i = 0; i < static_cast<int>(shapes_.prims.size()); ++i) {
        const Prim& prim = shapes_.prims[i];
        if (prim.group >= 0 || (i == q.source && q.sourceSkipped)) continue;
        const bool mesh = IsMesh(prim.kind);
        const double reach = mesh ? nearest : nearest + TieTolerance(nearest);
        Hit candidate;
        if (!IntersectPrim(shapes_, i, q.ray, q.tMin, reach, q.source, &candidate)) continue;
        if (mesh && shapes_.oneSidedMeshes && MeshFacesAway(shapes_, i, q.ray.dir)) continue;
        *hit = candidate;
        found = true;
        nearest = mesh ? candidate.t : std::max(q.tMin, candidate.t - TieTolerance(candidate.t));
    }
    return found;
}

bool BruteForceAggregate::Occluded(const TraceRay& q, int* occluder) const {
    for (int i = 0; i < static_cast<int>(shapes_.prims.size()); ++i) {
        const Prim& prim = shapes_.prims[i];
        if (prim.group >= 0 || (i == q.source && q.sourceSkipped)) continue;
        if (!PrimBlocks(shapes_, i, q.ray, q.tMin, q.tMax, q.source)) continue;
        if (!IsMesh(prim.kind)) {
            if (occluder) *occluder = i;
        } else if (shapes_.oneSidedMeshes && MeshFacesAway(shapes_, i, q.ray.dir)) {
            continue;
        }
        return true;
    }
    return false;
}

}  // namespace sfft
