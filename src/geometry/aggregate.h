// What the integrator asks of a scene's shapes: the nearest hit and whether anything lies on a
// ray, one ray at a time or for coherent groups of rays. EmbreeScene (src/embree) answers it
// fast; BruteForceAggregate answers it by testing every primitive, as the definition the
// accelerator is checked against and a stand-in for the integrator's unit tests.
#pragma once

#include <cmath>

#include "geometry/shapes.h"

namespace sfft {

// A query ray: `source` is the primitive the ray leaves from (-1 for eye rays); it is never
// hit again when it is opaque, and only by its far side when it is a transparent quadric.
struct TraceRay {
    Ray ray;
    double tMin = 0.0, tMax = 1e300;
    int source = -1;
    bool sourceSkipped = false;  // the source may not be hit at all
    // For rays leaving a mesh triangle: its normal on the side the ray leaves towards. The
    // float origin handed to Embree is moved off the surface along it.
    Vec3 offsetNormal{0.0};
};

struct OcclusionResult {
    bool blocked = false;
    int occluder = -1;  // as Aggregate::Occluded's `occluder`
};

// Where a quadric and a mesh coincide (a box standing on a floor polygon), the reference finds
// the quadric: it tests quadrics at once and flat objects later, keeping only strictly nearer
// hits. Every aggregate lets quadric and other non-mesh hits win ties within this tolerance:
// they count up to TieTolerance(t) beyond the nearest hit t so far, and a mesh hit must then
// lie more than TieTolerance(their t) before them to win.
inline double TieTolerance(double t) {
    return 2e-6 * std::fabs(t);
}

// Whether a ray leaving primitive `prim` may not meet it at all (TraceRay::sourceSkipped): the
// reference never lets a ray that leaves a flat primitive meet it again, nor one that leaves an
// opaque quadric from outside (`inside`: the ray travels inside it). Glyphs, patches and groups
// are not convex: they may meet themselves.
inline bool SkipsSource(const ShapeSet& shapes, int prim, bool inside) {
    const Prim& p = shapes.prims[prim];
    switch (p.kind) {
        case PrimKind::Polygon:
        case PrimKind::Triangle:
            return p.group < 0;
        case PrimKind::Sphere:
        case PrimKind::Box:
        case PrimKind::Cone:
            return p.group < 0 && !inside && p.opaque;
        default:
            return false;
    }
}

// Every ray that leaves a surface point p of `prim`, child or shadow ray, going along `dir`
// from tMin: it may not meet `prim` where SkipsSource says so, and one leaving a mesh triangle
// (`geometricNormal` its face normal, zero for other primitives) starts off the side it leaves
// towards.
// SpawnRayAt makes it in place, every field written once (in a batch of rays, where a copy from
// the stack would wait on store forwarding, and zeroing it first costs a string store).
inline void SpawnRayAt(const ShapeSet& shapes, int prim, const Vec3& p, const Vec3& geometricNormal,
                       const Vec3& dir, bool inside, double tMin, TraceRay* ray) {
    ray->ray = {p, dir};
    ray->tMin = tMin;
    ray->tMax = TraceRay{}.tMax;
    ray->source = prim;
    ray->sourceSkipped = SkipsSource(shapes, prim, inside);
    ray->offsetNormal = geometricNormal == Vec3(0.0)            ? geometricNormal
                        : glm::dot(dir, geometricNormal) >= 0.0 ? geometricNormal
                                                                : -geometricNormal;
}
inline TraceRay SpawnRay(const ShapeSet& shapes, int prim, const Vec3& p,
                         const Vec3& geometricNormal, const Vec3& dir, bool inside, double tMin) {
    TraceRay ray;
    SpawnRayAt(shapes, prim, p, geometricNormal, dir, inside, tMin, &ray);
    return ray;
}

class Aggregate {
  public:
    virtual ~Aggregate() = default;

    virtual bool Intersect(const TraceRay& ray, Hit* hit) const = 0;
    // Intersect on each of `count` coherent rays (neighbouring eye rays); an accelerator may
    // trace them together.
    virtual void IntersectCoherent(const TraceRay* rays, int count, Hit* hits, bool* found) const;
    // Whether anything lies on the ray; a primitive other than a mesh found in the way may be
    // stored in `occluder` (a hint for the next query, so which one of several is not fixed).
    virtual bool Occluded(const TraceRay& ray, int* occluder = nullptr) const = 0;
    // Occluded on each of `count` coherent rays (the samples of an area light from one point).
    virtual void OccludedCoherent(const TraceRay* rays, int count, OcclusionResult* results) const;
    // Sets up the calling thread for queries (the floating-point modes an accelerator wants);
    // every thread that queries calls it first.
    virtual void PrepareThread() const {}
};

// Tests every primitive outside groups in turn, in double precision throughout.
class BruteForceAggregate final : public Aggregate {
  public:
    explicit BruteForceAggregate(const ShapeSet& shapes) : shapes_(shapes) {}

    bool Intersect(const TraceRay& ray, Hit* hit) const override;
    bool Occluded(const TraceRay& ray, int* occluder = nullptr) const override;

  private:
    const ShapeSet& shapes_;
};

}  // namespace sfft
