// The path the reference records for a CSG hit, for --compat=rtrace shading.
//
// rtrace (csg.c) evaluates a CSG tree lazily: each node takes the first crossing of each child
// beyond a distance and asks a child again for its next crossing when the current one does not
// bound the result. Every primitive crossing is stamped with a global tree path (a depth and
// one left/right bit per level) as it is found, and csg_normal later walks that path from the
// root to decide which nodes' surface, refraction and textures the hit inherits. The path is
// exact for a node's first crossing of each child, but csg_sec_intersect steps its depth back
// before it combines its children, so a crossing found by asking a child again is stamped one
// level short (and a subtree asked again overwrites the bit of the level above it): the walk
// then stops early, or turns into the other branch, and the hit misses attributes of the nodes
// it skipped (sff.md §12; docs/format-notes.md).
//
// This reproduces that evaluation over crossing lists on the reference's binary tree, to learn
// which path the reference records for a hit. It is not used to decide the hit itself.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "geometry/csg.h"

namespace sfft {

// A node of the reference's binary CSG tree: a CSG node (two children), or a leaf (a primitive
// or a list) whose crossings along the ray are crossing list `leaf`.
struct RtraceCsgNode {
    int left = -1, right = -1;
    CsgOp op = CsgOp::Union;
    int leaf = -1;
    bool IsLeaf() const { return leaf >= 0; }
};

struct RtraceCsgHit {
    bool found = false;
    double t = 0.0;
    int leaf = -1;  // the crossing list it is from, and its index there
    int index = -1;
    int depth = 0;  // the tree path stamped on it: its depth and its left/right bits
    std::uint8_t bits = 0;
};

// The crossings of leaf list `leaf`, in increasing t, all beyond the ray's start.
using RtraceCrossingsFn = std::function<const std::vector<Crossing>&(int leaf)>;
// Whether the reference looks into node `node` for crossings beyond distance `min`: it does
// only where the ray from there meets the node's box. That decides which path bits are left
// behind when paths are deeper than 8 levels, where the bits repeat (-infinity: the ray's start).
using RtraceReachesFn = std::function<bool(int node, double min)>;

// The reference's first hit of the tree rooted at `root`, with the path it records. A child
// asked again beyond distance d gives its first crossing beyond d plus a relative 1e-9 (the
// reference's threshold distance, in scale-free form). Without `reaches`, every node is
// looked into.
RtraceCsgHit RtraceCsgFirstHit(const std::vector<RtraceCsgNode>& nodes, int root,
                               const RtraceCrossingsFn& crossings,
                               const RtraceReachesFn& reaches = nullptr);

// Where csg_normal's walk along a recorded path stops: from the root, one step per level of
// the depth, to the left or right child by the level's bit (bits repeat every 8 levels, as the
// reference indexes them), stopping before a leaf. The hit inherits what is explicit on the
// nodes from the root to the node returned, and what is not from its own primitive.
int RtraceCsgWalkEnd(const std::vector<RtraceCsgNode>& nodes, int root, int depth,
                     std::uint8_t bits);

}  // namespace sfft
