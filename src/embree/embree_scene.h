// The one place that talks to Embree (3.x API): the accelerator over a ShapeSet. Quadrics are
// user geometry that call the double-precision intersectors of src/geometry; polygons and
// triangles are native meshes; the complex primitives (transformed quadrics, glyphs, patches,
// groups: CSG trees and lists) are user geometry over IntersectComplex (geometry/shapes.h).
#pragma once

#include <memory>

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
    int occluder = -1;  // as Occluded's `occluder`
};

// How many of the user-geometry primitives' boxes (top level, meshes aside) cover a point of
// their union box on average: the sum of their volumes over the union's (0 for a flat union).
// Where it is high, user primitives are clusters of neighbours (embree_scene.cpp says why).
double UserBoxDepth(const ShapeSet& rs);

class EmbreeScene {
  public:
    // `cullBackfaces`: rays never hit polygons and triangles from behind (rtrace b1, b2): a
    // polygon whose normal, a triangle whose three vertex normals, point along the ray.
    EmbreeScene(const ShapeSet& scene, bool cullBackfaces = false);
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    bool Intersect(const TraceRay& ray, Hit* hit) const;
    // Intersects `count` coherent rays (neighbouring eye rays) as Embree streams, which
    // traverse together: the same hits as Intersect on each, found faster.
    void IntersectCoherent(const TraceRay* rays, int count, Hit* hits, bool* found) const;
    // Whether anything lies on the ray; a quadric or complex primitive found in the way is
    // stored in `occluder` (meshes leave it unchanged).
    bool Occluded(const TraceRay& ray, int* occluder = nullptr) const;
    // Occluded for `count` coherent rays (the samples of an area light from one point), traced
    // as Embree streams.
    void OccludedCoherent(const TraceRay* rays, int count, OcclusionResult* results) const;

    // Sets the flush-to-zero and denormals-are-zero modes Embree wants; call in every thread.
    static void PrepareThread();

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace sfft
