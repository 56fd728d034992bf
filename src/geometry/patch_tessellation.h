// Triangle meshes of bicubic patches through OpenSubdiv: each patch becomes the uniform bicubic
// B-spline cage whose limit surface is exactly the patch, tessellated and evaluated by Bfr.
#pragma once

#include <array>
#include <cstdint>
#include <glm/vec2.hpp>
#include <vector>

#include "geometry/patch.h"

namespace sfft {

struct PatchMesh {
    std::vector<Vec3> positions;
    std::vector<Vec3> normals;                       // unit, oriented like PatchNormal
    std::vector<glm::dvec2> uv;                      // each vertex's patch parameters
    std::vector<std::array<uint32_t, 3>> triangles;  // counter-clockwise about the normals
    std::vector<uint32_t> trianglePatch;             // index of the patch it approximates
};

constexpr int kMaxPatchRate = 256;

// An upper bound on the distance between a patch and its tessellation at `rate` (a rate x rate
// grid of parameter squares, two triangles each): the bound of Filip, Magedson and Markot
// (1986) with the second derivatives bounded by the control net.
double PatchTessellationErrorBound(const Patch& p, int rate);
// The smallest rate whose bound is at most maxChordError for every patch, within
// [1, kMaxPatchRate]. One rate for all, so that neighbours agree along shared boundaries.
int AutoRate(const std::vector<Patch>& patches, double maxChordError);

// Each patch as a rate x rate grid; throws std::invalid_argument outside [1, kMaxPatchRate].
// Bfr evaluates the points and the partials of the normals. Vertices are not shared between
// patches, but points on a boundary come from the exact Bezier form at exact multiples of
// 1/rate, so two patches that share a boundary curve (running the same way) give
// bit-identical points along it.
PatchMesh TessellatePatches(const std::vector<Patch>& patches, int rate);

}  // namespace sfft
