#include "geometry/csg_rtrace.h"

#include <gtest/gtest.h>

namespace sfft {
namespace {

// A closed solid occupying [t0, t1] along the ray.
std::vector<Crossing> Interval(double t0, double t1, int leaf) {
    return {{t0, true, leaf, false}, {t1, false, leaf, false}};
}

RtraceCsgNode Leaf(int list) {
    RtraceCsgNode n;
    n.leaf = list;
    return n;
}

RtraceCsgNode Node(CsgOp op, int left, int right) {
    RtraceCsgNode n;
    n.op = op;
    n.left = left;
    n.right = right;
    return n;
}

// Root (node 4) = union of X (node 3) and D; X = A - B.
struct DemoTree {
    std::vector<RtraceCsgNode> nodes{Leaf(0), Leaf(1), Leaf(2), Node(CsgOp::Difference, 0, 1),
                                     Node(CsgOp::Union, 3, 2)};
    std::vector<std::vector<Crossing>> lists;
    RtraceCsgHit First() const {
        return RtraceCsgFirstHit(nodes, 4,
                                 [&](int l) -> const std::vector<Crossing>& { return lists[l]; });
    }
};

// A crossing each child gives first is stamped with its whole path: the walk reaches X.
TEST(RtraceCsg, FirstCrossingsKeepTheirPath) {
    DemoTree tree;
    tree.lists = {Interval(1, 10, 0), {}, Interval(20, 21, 2)};
    const RtraceCsgHit hit = tree.First();
    ASSERT_TRUE(hit.found);
    EXPECT_EQ(hit.t, 1.0);
    EXPECT_EQ(hit.leaf, 0);
    EXPECT_EQ(hit.depth, 1);
    EXPECT_EQ(RtraceCsgWalkEnd(tree.nodes, 4, hit.depth, hit.bits), 3);
}

// The ray enters B, then A: B's exit bounds the result, and the reference found it by asking
// B again after X stepped its depth back, so its path stops at the root and the hit misses
// what X gives (the subtracted surface shows its own surface).
TEST(RtraceCsg, CrossingsAskedForAgainAreStampedShort) {
    DemoTree tree;
    tree.lists = {Interval(1, 10, 0), Interval(0.5, 3, 1), Interval(20, 21, 2)};
    const RtraceCsgHit hit = tree.First();
    ASSERT_TRUE(hit.found);
    EXPECT_EQ(hit.t, 3.0);
    EXPECT_EQ(hit.leaf, 1);
    EXPECT_EQ(hit.depth, 0);
    EXPECT_EQ(RtraceCsgWalkEnd(tree.nodes, 4, hit.depth, hit.bits), 4);
}

// The root's own combination keeps depth 0 but its last bit says "right": a left subtree
// asked again by the root is stamped as if it were on the right.
TEST(RtraceCsg, RootAskingAgainLeavesTheRightBit) {
    DemoTree tree;
    // Inside D from the start (its first crossing leaves it), X entered before D is left.
    tree.lists = {Interval(1, 10, 0), {}, {{5, false, 2, false}}};
    const RtraceCsgHit hit = tree.First();
    ASSERT_TRUE(hit.found);
    EXPECT_EQ(hit.t, 10.0);  // A's exit, found by asking X again beyond D's exit
    EXPECT_EQ(hit.depth, 1);
    EXPECT_EQ(hit.bits & 1, 1);
    EXPECT_EQ(RtraceCsgWalkEnd(tree.nodes, 4, hit.depth, hit.bits), 4);  // D is a leaf: stop
}

// Only nodes whose boxes the ray meets are looked into.
TEST(RtraceCsg, NodesOutOfReachAreNotLookedInto) {
    DemoTree tree;
    tree.lists = {Interval(1, 10, 0), Interval(0.5, 3, 1), Interval(20, 21, 2)};
    const RtraceCsgHit hit = RtraceCsgFirstHit(
        tree.nodes, 4, [&](int l) -> const std::vector<Crossing>& { return tree.lists[l]; },
        [](int node, double) { return node != 1; });
    ASSERT_TRUE(hit.found);
    EXPECT_EQ(hit.t, 1.0);  // B is never seen
}

// Path bits repeat every 8 levels: the ninth step reads the first step's bit.
TEST(RtraceCsg, WalkReadsBitsModuloEight) {
    std::vector<RtraceCsgNode> nodes;
    // A chain of unions 10 deep down the left children, with leaves on the right; its top.
    auto chain = [&] {
        nodes.push_back(Leaf(0));
        int top = static_cast<int>(nodes.size() - 1);
        for (int i = 0; i < 10; ++i) {
            nodes.push_back(Leaf(0));
            nodes.push_back(Node(CsgOp::Union, top, static_cast<int>(nodes.size() - 1)));
            top = static_cast<int>(nodes.size() - 1);
        }
        return top;
    };
    const int left = chain(), right = chain();
    nodes.push_back(Node(CsgOp::Union, left, right));
    const int root = static_cast<int>(nodes.size() - 1);
    auto down = [&](int node, int steps) {
        for (int i = 0; i < steps; ++i) node = nodes[node].left;
        return node;
    };
    EXPECT_EQ(RtraceCsgWalkEnd(nodes, root, 9, 0x00), down(left, 8));
    // Right at the first step, then left; the ninth step turns right again, onto a leaf.
    EXPECT_EQ(RtraceCsgWalkEnd(nodes, root, 9, 0x01), down(right, 7));
}

}  // namespace
}  // namespace sfft
