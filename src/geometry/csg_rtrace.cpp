#include "geometry/csg_rtrace.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace sfft {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// A child's current crossing during one node's evaluation.
struct Current {
    RtraceCsgHit hit;
    int child = -1;  // the child it is from, asked again for its next crossing
    int enter = 0;   // 0: the primitive's own classification; 1: leaving; 2: entering
    double T() const { return hit.found ? hit.t : kInfinity; }
};

class LazyWalk {
  public:
    LazyWalk(const std::vector<RtraceCsgNode>& nodes, const RtraceCrossingsFn& crossings,
             const RtraceReachesFn& reaches)
        : nodes_(nodes), crossings_(crossings), reaches_(reaches) {}

    // The root is evaluated at depth 0 and keeps that depth while it combines.
    Current Root(int root) {
        depth_ = 0;
        return Children(nodes_[root], -kInfinity, /*root=*/true);
    }

  private:
    void Save(int side) {
        const std::uint8_t bit = static_cast<std::uint8_t>(1u << (depth_ & 7));
        bits_ =
            side ? static_cast<std::uint8_t>(bits_ | bit) : static_cast<std::uint8_t>(bits_ & ~bit);
    }

    // The first crossing of `node` beyond `min`.
    Current Ask(int node, double min) {
        const RtraceCsgNode& n = nodes_[node];
        Current c;
        c.child = node;
        if (reaches_ && !reaches_(node, min)) return c;
        if (n.IsLeaf()) {
            const std::vector<Crossing>& list = crossings_(n.leaf);
            const auto next = std::upper_bound(list.begin(), list.end(), min,
                                               [](double v, const Crossing& x) { return v < x.t; });
            if (next != list.end()) {
                c.hit = {true,   next->t, n.leaf, static_cast<int>(next - list.begin()),
                         depth_, bits_};
            }
        } else {
            c = Children(n, min, /*root=*/false);
        }
        c.child = node;
        return c;
    }

    // Asks the child of `c` again, beyond `d`, at the current depth.
    Current Again(const Current& c, double d) {
        return Ask(c.child, d + 1e-9 * std::max(1.0, std::abs(d)));
    }

    bool Entering(const Current& c) const {
        if (c.enter != 0) return c.enter == 2;
        return crossings_(c.hit.leaf)[c.hit.index].entering;
    }

    static Current Classified(Current c, bool entering) {
        c.enter = entering ? 2 : 1;
        return c;
    }

    Current Children(const RtraceCsgNode& n, double min, bool root) {
        if (!root) ++depth_;
        Save(0);
        Current a = Ask(n.left, min);
        if (!a.hit.found && n.op != CsgOp::Union) {
            if (!root) --depth_;
            return {};
        }
        Save(1);
        Current b = Ask(n.right, min);
        if (!root) --depth_;  // before combining: crossings asked for again are stamped here
        if (!b.hit.found && (n.op == CsgOp::Intersection || !a.hit.found)) return {};
        if (n.op != CsgOp::Difference && a.T() > b.T()) std::swap(a, b);
        switch (n.op) {
            case CsgOp::Union:
                return Union(a, b);
            case CsgOp::Difference:
                return Difference(a, b);
            case CsgOp::Intersection:
                return Intersection(a, b);
        }
        return {};
    }

    // `a` is the nearer crossing.
    Current Union(Current a, Current b) {
        for (;;) {
            if (!b.hit.found || Entering(b)) return Classified(a, Entering(a));
            Current next = Again(a, b.hit.t);  // a's crossings inside b bound nothing
            if (!next.hit.found) return Classified(b, false);
            a = b;
            b = next;
        }
    }

    // `a` is the left solid's crossing, `b` the subtracted one's.
    Current Difference(Current a, Current b) {
        for (;;) {
            if (a.T() < b.T()) {
                if (!b.hit.found || Entering(b)) return Classified(a, Entering(a));
                a = Again(a, b.hit.t);
                if (!a.hit.found) return {};
                continue;
            }
            if (!a.hit.found) return {};
            if (!Entering(a)) return Classified(b, !Entering(b));
            Current next = Again(b, a.hit.t);
            if (!next.hit.found) return Classified(a, true);
            b = next;
        }
    }

    // `a` is the nearer crossing.
    Current Intersection(Current a, Current b) {
        for (;;) {
            if (!Entering(b)) return Classified(a, Entering(a));
            Current next = Again(a, b.hit.t);
            if (!next.hit.found) return {};
            a = b;
            b = next;
        }
    }

    const std::vector<RtraceCsgNode>& nodes_;
    const RtraceCrossingsFn& crossings_;
    const RtraceReachesFn& reaches_;
    int depth_ = 0;
    std::uint8_t bits_ = 0;
};

}  // namespace

RtraceCsgHit RtraceCsgFirstHit(const std::vector<RtraceCsgNode>& nodes, int root,
                               const RtraceCrossingsFn& crossings, const RtraceReachesFn& reaches) {
    if (nodes[root].IsLeaf()) return {};
    return LazyWalk(nodes, crossings, reaches).Root(root).hit;
}

int RtraceCsgWalkEnd(const std::vector<RtraceCsgNode>& nodes, int root, int depth,
                     std::uint8_t bits) {
    int node = root;
    for (int i = 0; i < depth; ++i) {
        const RtraceCsgNode& n = nodes[node];
        const int child = (bits >> (i & 7)) & 1 ? n.right : n.left;
        if (nodes[child].IsLeaf()) break;
        node = child;
    }
    return node;
}

}  // namespace sfft
