// The one place that talks to Embree (3.x API): the accelerator over a ShapeSet. Quadrics are
// user geometry that call the double-precision intersectors of src/geometry; polygons and
// triangles are native meshes; the complex primitives (transformed quadrics, glyphs, patches,
// groups: CSG trees and lists) are user geometry over IntersectPrim (geometry/shapes.h).
#pragma once

#include <memory>

#include "geometry/aggregate.h"

namespace sfft {

// How many of the user-geometry primitives' boxes (top level, meshes aside) cover a point of
// their union box on average: the sum of their volumes over the union's (0 for a flat union).
// Where it is high, user primitives are clusters of neighbours (embree_scene.cpp says why).
double UserBoxDepth(const ShapeSet& rs);

class EmbreeScene final : public Aggregate {
  public:
    explicit EmbreeScene(const ShapeSet& scene);
    ~EmbreeScene() override;
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    bool Intersect(const TraceRay& ray, Hit* hit) const override;
    // As Embree packets of 16, which traverse together, found faster: the same hits as
    // Intersect but where two primitives lie within TieTolerance, or a ray grazes an edge,
    // where the traversal order decides (bench/raw_rays counts them).
    void IntersectCoherent(const TraceRay* rays, int count, Hit* hits, bool* found) const override;
    // The occluder stored is a quadric or complex primitive; meshes leave it unchanged.
    bool Occluded(const TraceRay& ray, int* occluder = nullptr) const override;
    // As an Embree stream of the rays that may meet something.
    void OccludedCoherent(const TraceRay* rays, int count, OcclusionResult* results) const override;

    // Sets the flush-to-zero and denormals-are-zero modes Embree wants.
    void PrepareThread() const override;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace sfft
