#include "geometry/csg.h"

#include <algorithm>
#include <cmath>

namespace sfft {

namespace {

bool Combine(CsgOp op, bool a, bool b) {
    switch (op) {
        case CsgOp::Union:
            return a || b;
        case CsgOp::Intersection:
            return a && b;
        case CsgOp::Difference:
            return a && !b;
    }
    return false;
}

// Whether the ray is inside a solid just beyond `t`: as the reference decides, by whether the
// solid's next crossing after `t` leaves it. For closed solids that is the usual inside; for
// open surfaces (cones, polygons) it is what the reference takes them to enclose.
bool InsideAfter(const std::vector<Crossing>& c, double t) {
    const auto next = std::upper_bound(c.begin(), c.end(), t,
                                       [](double v, const Crossing& x) { return v < x.t; });
    return next != c.end() && !next->entering;
}

// The reference's rule for one crossing of one side: it bounds the result when the other
// side's state there lets it (sff.md §12; the lazy walk of the reference's csg.c).
bool Bounds(CsgOp op, bool fromRight, bool otherInside) {
    switch (op) {
        case CsgOp::Union:
            return !otherInside;
        case CsgOp::Intersection:
            return otherInside;
        case CsgOp::Difference:
            return fromRight ? otherInside : !otherInside;
    }
    return false;
}

Crossing AsResult(Crossing c, CsgOp op, bool fromRight) {
    // The surface of a subtracted solid faces the other way in the result.
    if (fromRight && op == CsgOp::Difference) {
        c.flip = !c.flip;
        c.entering = !c.entering;
    }
    return c;
}

}  // namespace

std::vector<Crossing> CombineCsg(CsgOp op, const std::vector<Crossing>& left,
                                 const std::vector<Crossing>& right, double tolerance) {
    std::vector<Crossing> out;
    size_t i = 0, j = 0;
    while (i < left.size() || j < right.size()) {
        // The next group of crossings within the tolerance of each other.
        const double t = (j >= right.size() || (i < left.size() && left[i].t <= right[j].t))
                             ? left[i].t
                             : right[j].t;
        const double end = t + tolerance * std::max(1.0, std::abs(t));
        size_t i1 = i, j1 = j;
        while (i1 < left.size() && left[i1].t <= end) ++i1;
        while (j1 < right.size() && right[j1].t <= end) ++j1;
        if (i1 > i && j1 > j) {
            // Both solids change here (coincident faces): only a net change of the result is
            // a boundary, so no zero-length sliver is left behind.
            const double before = std::nextafter(t, -INFINITY);
            const bool was = Combine(op, InsideAfter(left, before), InsideAfter(right, before));
            const bool now = Combine(op, InsideAfter(left, end), InsideAfter(right, end));
            if (was != now) {
                // In a difference the boundary belongs to the subtracted solid when that is
                // what changed.
                const bool subtracted = op == CsgOp::Difference &&
                                        InsideAfter(right, end) != InsideAfter(right, before);
                Crossing c = subtracted ? right[j] : left[i];
                c.entering = now;
                if (subtracted) c.flip = !c.flip;
                out.push_back(c);
            }
        } else {
            for (size_t k = i; k < i1; ++k)
                if (Bounds(op, false, InsideAfter(right, left[k].t)))
                    out.push_back(AsResult(left[k], op, false));
            for (size_t k = j; k < j1; ++k)
                if (Bounds(op, true, InsideAfter(left, right[k].t)))
                    out.push_back(AsResult(right[k], op, true));
        }
        i = i1;
        j = j1;
    }
    return out;
}

}  // namespace sfft
