#include "geometry/csg.h"

#include <gtest/gtest.h>

namespace sfft {
namespace {

// A closed solid occupying [t0, t1] along the ray.
std::vector<Crossing> Interval(double t0, double t1, int leaf) {
    return {{t0, true, leaf, false}, {t1, false, leaf, false}};
}

std::vector<double> Times(const std::vector<Crossing>& c) {
    std::vector<double> t;
    for (const Crossing& x : c) t.push_back(x.t);
    return t;
}

TEST(Csg, UnionIntersectionDifferenceOfIntervals) {
    const auto a = Interval(1, 4, 1), b = Interval(2, 6, 2);
    EXPECT_EQ(Times(CombineCsg(CsgOp::Union, a, b)), (std::vector<double>{1, 6}));
    EXPECT_EQ(Times(CombineCsg(CsgOp::Intersection, a, b)), (std::vector<double>{2, 4}));
    const auto d = CombineCsg(CsgOp::Difference, a, b);
    ASSERT_EQ(Times(d), (std::vector<double>{1, 2}));
    EXPECT_TRUE(d[0].entering);
    EXPECT_FALSE(d[1].entering);
    EXPECT_EQ(d[1].leaf, 2);
    EXPECT_TRUE(d[1].flip);  // the subtracted solid's surface faces into it
}

TEST(Csg, DisjointAndContained) {
    EXPECT_TRUE(CombineCsg(CsgOp::Intersection, Interval(1, 2, 1), Interval(3, 4, 2)).empty());
    EXPECT_TRUE(CombineCsg(CsgOp::Difference, Interval(2, 3, 1), Interval(1, 4, 2)).empty());
    const auto hollow = CombineCsg(CsgOp::Difference, Interval(1, 4, 1), Interval(2, 3, 2));
    EXPECT_EQ(Times(hollow), (std::vector<double>{1, 2, 3, 4}));
}

TEST(Csg, RayStartingInsideASolid) {
    // Only the exit of a is ahead: the ray starts inside it.
    const std::vector<Crossing> a{{3, false, 1, false}};
    const auto b = Interval(1, 2, 2);
    EXPECT_EQ(Times(CombineCsg(CsgOp::Union, a, b)), (std::vector<double>{3}));
    EXPECT_EQ(Times(CombineCsg(CsgOp::Difference, a, b)), (std::vector<double>{1, 2, 3}));
}

TEST(Csg, CoincidentFacesLeaveNoSliver) {
    // A box minus a box sharing its far face; and sharing its near face.
    EXPECT_EQ(Times(CombineCsg(CsgOp::Difference, Interval(0, 2, 1), Interval(1, 2, 2))),
              (std::vector<double>{0, 1}));
    EXPECT_EQ(Times(CombineCsg(CsgOp::Difference, Interval(0, 2, 1), Interval(0, 1, 2))),
              (std::vector<double>{1, 2}));
    // Faces that agree only to rounding count as one.
    EXPECT_EQ(Times(CombineCsg(CsgOp::Difference, Interval(0, 2, 1), Interval(1, 2 + 1e-13, 2))),
              (std::vector<double>{0, 1}));
    // Two touching solids unite into one.
    EXPECT_EQ(Times(CombineCsg(CsgOp::Union, Interval(0, 1, 1), Interval(1, 2, 2))),
              (std::vector<double>{0, 2}));
}

TEST(Csg, NestedTrees) {
    // (a - b) | c, with c filling b's hole partly.
    const auto ab = CombineCsg(CsgOp::Difference, Interval(0, 10, 1), Interval(2, 8, 2));
    const auto abc = CombineCsg(CsgOp::Union, ab, Interval(3, 5, 3));
    EXPECT_EQ(Times(abc), (std::vector<double>{0, 2, 3, 5, 8, 10}));
    // ((a - b) & d): the nested result classifies like a closed solid.
    EXPECT_EQ(Times(CombineCsg(CsgOp::Intersection, ab, Interval(1, 9, 4))),
              (std::vector<double>{1, 2, 8, 9}));
}

TEST(Csg, OpenSurfacesFollowTheReference) {
    // An open cone crossed once, entering, with no way out: the reference takes the ray to be
    // outside beyond it. Intersected with a box it bounds the result only where the box's
    // next crossing leaves it.
    const std::vector<Crossing> cone{{5, true, 1, false}};
    const auto box = Interval(4, 10, 2);
    const auto inside = CombineCsg(CsgOp::Intersection, cone, box);
    EXPECT_EQ(Times(inside), (std::vector<double>{5}));
    EXPECT_EQ(inside[0].leaf, 1);
    // The cone crossed before the box is entered: the box's entry is not a boundary.
    EXPECT_TRUE(
        CombineCsg(CsgOp::Intersection, std::vector<Crossing>{{3, true, 1, false}}, box).empty());
}

}  // namespace
}  // namespace sfft
