// Constructive solid geometry through ray interval lists (SFF object 66). A solid is described
// along a ray by its boundary crossings, each entering or leaving; a CSG node combines its two
// children's crossings into its own.
#pragma once

#include <vector>

#include "scene/scene.h"

namespace sfft {

struct Crossing {
    double t;
    bool entering;             // the ray enters the solid here
    int leaf;                  // the primitive whose surface this is
    bool flip;                 // the leaf's outward normal must be flipped (a subtracted part)
    float u = 0.0f, v = 0.0f;  // surface parameters where the leaf has them (triangles)
    Vec3 normal{0.0};          // the leaf's outward normal, where the leaf computes it here
};

// The crossings of `op` applied to two solids, both given by their crossings in increasing t.
// As in the reference, a ray is inside a solid where its next crossing leaves it, and a
// crossing of one solid bounds the result when the other's state there allows it (union:
// outside the other; intersection: inside; difference: a left crossing outside the right
// solid, a right crossing inside the left one, turned around). For closed solids this is the
// usual interval combination; it also fixes what open surfaces (cones, polygons) enclose.
// Crossings of both solids within a relative `tolerance` of each other count as simultaneous
// and bound the result only where its state changes, so coincident faces (a box minus a box
// sharing a face) leave no zero-length slivers.
std::vector<Crossing> CombineCsg(CsgOp op, const std::vector<Crossing>& left,
                                 const std::vector<Crossing>& right, double tolerance = 1e-9);

}  // namespace sfft
