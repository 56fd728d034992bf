// Where the reference renderer's choices change pictures, what sfftrace does: one policy, set
// from the command line (--compat, --backface and rtrace's words, app/cli.cpp). Its defects
// (docs/format-notes.md, "Reference defects that change pictures") are reproduced or fixed,
// and polygons and triangles facing away may be culled. The builder asks it what to leave out
// and how to shade, and keeps it in the RenderScene for the tracer; the accelerator sees only
// the outcome, one-sided meshes (ShapeSet::oneSidedMeshes). One reference rule holds whatever
// the policy, because the reference pictures of every scene need it: quadrics win ties with
// meshes (TieTolerance, geometry/aggregate.h).
#pragma once

#include <cstdint>

#include "render/options.h"
#include "util/transform.h"

namespace sfft {

// rtrace's b: 0, 1 (and 3), 2.
enum class BackfaceCulling : std::uint8_t { Off, WhileTracing, AlsoWhenReading };

struct CompatibilityPolicy {
    bool rtraceDefects = false;  // --compat=rtrace: reproduce the reference's defects
    BackfaceCulling backfaces = BackfaceCulling::Off;

    // Defect 1: a polygon with this normal (from world coordinates, as the reference computes
    // it) is never hit by the reference, so it is left out.
    bool HidesPolygon(const Vec3& worldNormal) const;
    // Defect 2: translucent shadows filter twice by an occluder the reference's cache holds.
    bool FiltersShadowsTwice(ShadowMode shadows) const {
        return rtraceDefects && shadows != ShadowMode::Opaque;
    }
    // Defect 3: CSG hits are shaded from the reference's shortened tree paths.
    bool ShadesCsgAsReference() const { return rtraceDefects; }
    // Defect 4: glyphs are hit only within the reference's boxes for them.
    bool CutsGlyphsByReferenceBoxes() const { return rtraceDefects; }

    // b2: polygons and triangles facing away from the view direction are not built at all.
    bool CullsWhenReading() const { return backfaces == BackfaceCulling::AlsoWhenReading; }
    // b1, b2: rays never meet polygons and triangles from behind.
    bool OneSidedMeshes() const { return backfaces != BackfaceCulling::Off; }
};

}  // namespace sfft
