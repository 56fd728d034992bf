#include "geometry/polygon.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iterator>
#include <limits>
#include <set>
#include <utility>

#include "util/roundoff.h"

namespace sfft {

namespace {

Vec3 NewellNormal(const std::vector<Vec3>& p) {
    Vec3 n(0.0);
    for (size_t i = 0; i < p.size(); ++i) {
        const Vec3& a = p[i];
        const Vec3& b = p[(i + 1) % p.size()];
        n.x += (a.y - b.y) * (a.z + b.z);
        n.y += (a.z - b.z) * (a.x + b.x);
        n.z += (a.x - b.x) * (a.y + b.y);
    }
    return n;
}

double Extent(const std::vector<Vec3>& p) {
    Bounds3 b;
    for (const Vec3& v : p) b.Extend(v);
    return glm::length(b.upper - b.lower);
}

struct Point2 {
    double x, y;
};

double Cross2(const Point2& o, const Point2& a, const Point2& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

bool SegmentsCross(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
    const double d1 = Cross2(a, b, c), d2 = Cross2(a, b, d);
    const double d3 = Cross2(c, d, a), d4 = Cross2(c, d, b);
    return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

bool Finite(const Point2& p) {
    return std::isfinite(p.x) && std::isfinite(p.y);
}

// The sign of Cross2(o, a, b) where rounding cannot have changed it (+1 left of o -> a, -1
// right), 0 where the points are too close to collinear to tell (or the products underflow).
int SureSide(const Point2& o, const Point2& a, const Point2& b) {
    const double l = (a.x - o.x) * (b.y - o.y), r = (a.y - o.y) * (b.x - o.x);
    const double det = l - r, bound = 1e-14 * (std::abs(l) + std::abs(r)) + 1e-290;
    return det > bound ? 1 : det < -bound ? -1 : 0;
}

bool LexLess(const Point2& a, const Point2& b) {
    return a.x < b.x || (a.x == b.x && a.y < b.y);
}

// Edge k runs from vertex k to k + 1 of the ring: k and k + 1 share a vertex, and so do the
// last and the first.
bool RingNeighbours(int e, int f, int m) {
    return f == (e + 1) % m || e == (f + 1) % m;
}

// Two edges of the ring that are not ring neighbours and that SegmentsCross calls crossing.
bool EdgesCross(const std::vector<Point2>& p, int e, int f) {
    const int m = static_cast<int>(p.size());
    return !RingNeighbours(e, f, m) && SegmentsCross(p[e], p[(e + 1) % m], p[f], p[(f + 1) % m]);
}

// The bounds of the finite points (infinite bounds, lower above upper, when there are none).
struct Box2 {
    double x0, y0, x1, y1;
};
Box2 FiniteBounds(const std::vector<Point2>& p) {
    const double inf = std::numeric_limits<double>::infinity();
    Box2 b{inf, inf, -inf, -inf};
    for (const Point2& q : p)
        if (Finite(q)) {
            b.x0 = std::min(b.x0, q.x), b.x1 = std::max(b.x1, q.x);
            b.y0 = std::min(b.y0, q.y), b.y1 = std::max(b.y1, q.y);
        }
    return b;
}

// Two vertices (nearly) at one point: where one has both its edges before it in the sweep and
// the other both after, the sweep never sets one's edges against the other's, and the signs
// SegmentsCross takes for them may be rounding noise.
bool NearbyVertices(const std::vector<Point2>& p) {
    const Box2 box = FiniteBounds(p);
    const double x0 = box.x0, y0 = box.y0, x1 = box.x1, y1 = box.y1;
    const double near = 1e-9 * std::max(x1 - x0, y1 - y0);
    if (!(near > 0.0)) return false;
    // By columns `near` wide, then upwards: a point's neighbour within `near` is the next one
    // in its column or one within `near` of its height in the next column.
    struct Key {
        long long column;
        double y;
        bool operator<(const Key& o) const {
            return column < o.column || (column == o.column && y < o.y);
        }
    };
    std::vector<Key> keys;
    for (const Point2& q : p)
        if (Finite(q)) keys.push_back({static_cast<long long>(std::floor((q.x - x0) / near)), q.y});
    std::sort(keys.begin(), keys.end());
    for (size_t i = 0; i < keys.size(); ++i) {
        if (i + 1 < keys.size() && keys[i + 1].column == keys[i].column &&
            keys[i + 1].y - keys[i].y <= near)
            return true;
        const auto next = std::lower_bound(keys.begin() + static_cast<long>(i), keys.end(),
                                           Key{keys[i].column + 1, keys[i].y - near});
        if (next != keys.end() && next->column == keys[i].column + 1 && next->y <= keys[i].y + near)
            return true;
    }
    return false;
}

enum class SweepResult { kNoCrossing, kCrossing, kUnsure };

// Shamos and Hoey's sweep over the ring's edges: before the sweep line reaches the first point
// where two edges meet, they have been next to each other along it, so only such pairs need
// SegmentsCross. That holds when every order the sweep took was certain: where edges touch,
// overlap or come too close to order, it gives up (kUnsure) instead of guessing. Edges with a
// point that is not finite are left to InfiniteEdgesCross.
SweepResult SweepForCrossings(const std::vector<Point2>& p) {
    const int m = static_cast<int>(p.size());
    struct Segment {
        Point2 l, r;  // lexicographically first and last endpoint
    };
    std::vector<Segment> seg(p.size());
    std::vector<int> events;  // 2k: edge k starts, 2k + 1: it ends
    events.reserve(2 * p.size());
    for (int k = 0; k < m; ++k) {
        const Point2 &a = p[k], &b = p[(k + 1) % m];
        if (!Finite(a) || !Finite(b)) continue;
        seg[k] = LexLess(a, b) ? Segment{a, b} : Segment{b, a};
        events.push_back(2 * k);
        events.push_back(2 * k + 1);
    }
    if (NearbyVertices(p)) return SweepResult::kUnsure;
    auto where = [&](int e) -> const Point2& { return e % 2 ? seg[e / 2].r : seg[e / 2].l; };
    // Ends before starts at one point, so that an edge leaving a vertex is never ordered
    // against the edge arriving there (they would tie).
    std::sort(events.begin(), events.end(), [&](int a, int b) {
        const Point2 &pa = where(a), &pb = where(b);
        if (LexLess(pa, pb)) return true;
        if (LexLess(pb, pa)) return false;
        if (a % 2 != b % 2) return a % 2 > b % 2;
        return a < b;
    });

    // Below along the sweep line: the later start judged against the earlier edge's line,
    // edges from one point by their other ends; a point against an edge's line.
    bool unsure = false;
    struct Below {
        using is_transparent = void;
        const std::vector<Segment>* seg;
        bool* unsure;
        bool operator()(int s, int t) const {
            const Segment &S = (*seg)[s], &T = (*seg)[t];
            if (!LexLess(S.l, T.l)) {
                int side = SureSide(T.l, T.r, S.l);
                if (side == 0 && S.l.x == T.l.x && S.l.y == T.l.y) side = SureSide(T.l, T.r, S.r);
                return Note(side) < 0;
            }
            return Note(SureSide(S.l, S.r, T.l)) > 0;
        }
        bool operator()(int s, const Point2& v) const {
            return Note(SureSide((*seg)[s].l, (*seg)[s].r, v)) > 0;
        }
        bool operator()(const Point2& v, int s) const {
            return Note(SureSide((*seg)[s].l, (*seg)[s].r, v)) < 0;
        }
        int Note(int side) const {
            if (side == 0) *unsure = true;
            return side;
        }
    };
    using Line = std::multiset<int, Below>;
    Line line(Below{&seg, &unsure});
    std::vector<Line::iterator> slot(p.size());

    auto check = [&](int e, int f) {
        if (RingNeighbours(e, f, m)) return SweepResult::kNoCrossing;
        const Point2 &a = p[e], &b = p[(e + 1) % m], &c = p[f], &d = p[(f + 1) % m];
        if (SegmentsCross(a, b, c, d)) return SweepResult::kCrossing;
        const int s1 = SureSide(a, b, c), s2 = SureSide(a, b, d);
        if (s1 != 0 && s1 == s2) return SweepResult::kNoCrossing;
        const int s3 = SureSide(c, d, a), s4 = SureSide(c, d, b);
        if (s3 != 0 && s3 == s4) return SweepResult::kNoCrossing;
        return SweepResult::kUnsure;
    };
    for (size_t i = 0; i < events.size();) {
        const Point2 point = where(events[i]);
        auto here = [&](size_t j) {
            return j < events.size() && where(events[j]).x == point.x &&
                   where(events[j]).y == point.y;
        };
        SweepResult r = SweepResult::kNoCrossing;
        for (; r == SweepResult::kNoCrossing && here(i) && events[i] % 2; ++i) {
            const Line::iterator it = slot[events[i] / 2], above = std::next(it);
            if (it != line.begin() && above != line.end()) r = check(*std::prev(it), *above);
            line.erase(it);
        }
        // The point against the edges passing it, which may not meet its own edges along the
        // sweep line: a vertex whose edges both end here, or one that an edge only nearly
        // misses.
        line.lower_bound(point);
        if (unsure) return SweepResult::kUnsure;
        for (; r == SweepResult::kNoCrossing && here(i); ++i) {
            const int k = events[i] / 2;
            const Line::iterator it = line.insert(k);
            if (unsure) return SweepResult::kUnsure;
            slot[k] = it;
            const Line::iterator above = std::next(it);
            if (it != line.begin()) r = check(*std::prev(it), k);
            if (r == SweepResult::kNoCrossing && above != line.end()) r = check(k, *above);
        }
        if (r != SweepResult::kNoCrossing) return r;
    }
    return SweepResult::kNoCrossing;
}

// The edges with a point at infinity, which neither the sweep nor the grid can place, against
// all others. (One with a point that is not a number crosses nothing.)
bool InfiniteEdgesCross(const std::vector<Point2>& p) {
    const int m = static_cast<int>(p.size());
    auto nan = [](const Point2& q) { return std::isnan(q.x) || std::isnan(q.y); };
    for (int e = 0; e < m; ++e) {
        const Point2 &a = p[e], &b = p[(e + 1) % m];
        if ((Finite(a) && Finite(b)) || nan(a) || nan(b)) continue;
        for (int f = 0; f < m; ++f)
            if (f != e && EdgesCross(p, e, f)) return true;
    }
    return false;
}

// Where edges lie on nearly one line, the signs SegmentsCross takes are rounding noise and it
// may call two of them crossing however far apart they are, beyond the sweep's reach. Such
// edges agree in direction and offset, so sorting by both finds them; SegmentsCross decides.
// Two edges along the axes are exempt: one of the two products in each Cross2 is exactly zero,
// so the signs are exact and a crossing of theirs is the sweep's to find.
bool CollinearEdgesCross(const std::vector<Point2>& p) {
    const int m = static_cast<int>(p.size());
    const Box2 box = FiniteBounds(p);
    const double x0 = box.x0, y0 = box.y0, x1 = box.x1, y1 = box.y1;
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1), pi = std::acos(-1.0);
    // Far wider than the noise, which leaves such edges' directions within about 1e-15 of each
    // other and their offsets within about 1e-15 of the extent.
    const double angleTolerance = 1e-6, offsetTolerance = 1e-6 * std::hypot(x1 - x0, y1 - y0);
    struct Line {
        double angle, offset;
        int edge;
        bool axis;
    };
    std::vector<Line> lines;
    for (int k = 0; k < m; ++k) {
        const Point2 &a = p[k], &b = p[(k + 1) % m];
        if (!Finite(a) || !Finite(b)) continue;
        double dx = b.x - a.x, dy = b.y - a.y;
        if (dy < 0 || (dy == 0 && dx < 0)) dx = -dx, dy = -dy;
        const double length = std::hypot(dx, dy);
        if (!(length > 0.0) || !std::isfinite(length)) continue;
        const double angle = std::atan2(dy, dx);  // [0, pi]
        const double offset = (dx * (a.y - cy) - dy * (a.x - cx)) / length;
        const bool axis = dx == 0 || dy == 0;
        lines.push_back({angle, offset, k, axis});
        // Directions near pi are also near 0, the other way round.
        if (angle > pi - angleTolerance) lines.push_back({angle - pi, -offset, k, axis});
    }
    std::sort(lines.begin(), lines.end(),
              [](const Line& u, const Line& v) { return u.angle < v.angle; });
    for (size_t i = 0, j = 0; i < lines.size(); i = j) {
        // A run of directions each within the tolerance of the one before, by offset.
        for (j = i + 1; j < lines.size() && lines[j].angle - lines[j - 1].angle <= angleTolerance;)
            ++j;
        if (j - i < 2) continue;
        std::sort(lines.begin() + static_cast<long>(i), lines.begin() + static_cast<long>(j),
                  [](const Line& u, const Line& v) { return u.offset < v.offset; });
        for (size_t u = i; u < j; ++u) {
            if (lines[u].axis) continue;
            // Later ones, and earlier ones along an axis (the rest met this one already).
            for (size_t v = u + 1; v < j && lines[v].offset - lines[u].offset <= offsetTolerance;
                 ++v) {
                const int e = lines[u].edge, f = lines[v].edge;
                if (e != f && std::abs(lines[u].angle - lines[v].angle) <= angleTolerance &&
                    EdgesCross(p, e, f))
                    return true;
            }
            for (size_t v = u; v-- > i && lines[u].offset - lines[v].offset <= offsetTolerance;) {
                const int e = lines[u].edge, f = lines[v].edge;
                if (!lines[v].axis) continue;
                if (e != f && std::abs(lines[u].angle - lines[v].angle) <= angleTolerance &&
                    EdgesCross(p, e, f))
                    return true;
            }
        }
    }
    return false;
}

// The sweep's fallback for outlines that touch themselves: SegmentsCross on every pair of edges
// that are not ring neighbours and share a cell of a grid of about one cell per edge. Each edge
// enters the cells along its segment, with a margin far above the rounding of the walk, so two
// edges that SegmentsCross calls crossing always share one.
bool GridFindsCrossing(const std::vector<Point2>& p) {
    const int m = static_cast<int>(p.size());
    // Named copies: a lambda below may capture them (C++17 lambdas take no structured bindings).
    const Box2 box = FiniteBounds(p);
    const double x0 = box.x0, y0 = box.y0, x1 = box.x1, y1 = box.y1;
    const double w = x1 - x0, h = y1 - y0;
    if (!(w >= 0.0) || !(h >= 0.0)) return false;  // no finite point
    double cell = std::sqrt(w * h / m);
    if (!(cell > 0.0)) cell = std::max(w, h) / m;
    if (!(cell > 0.0)) return false;  // a single point: nothing crosses
    const int nx = static_cast<int>(std::min<double>(m, std::max(1.0, std::ceil(w / cell))));
    const int ny = static_cast<int>(std::min<double>(m, std::max(1.0, std::ceil(h / cell))));
    const double cw = w > 0.0 ? w / nx : 1.0, ch = h > 0.0 ? h / ny : 1.0;
    const double pad = 1e-6;  // of a cell
    auto column = [&](double x) {
        return static_cast<int>(std::clamp(std::floor((x - x0) / cw), 0.0, nx - 1.0));
    };
    auto row = [&](double y) {
        return static_cast<int>(std::clamp(std::floor((y - y0) / ch), 0.0, ny - 1.0));
    };

    std::vector<std::pair<int, int>> entries;  // (cell, edge)
    for (int k = 0; k < m; ++k) {
        const Point2 &a = p[k], &b = p[(k + 1) % m];
        if (!Finite(a) || !Finite(b)) continue;
        const double lx = std::min(a.x, b.x), hx = std::max(a.x, b.x);
        const double ly = std::min(a.y, b.y), hy = std::max(a.y, b.y);
        const int c0 = column(lx - pad * cw), c1 = column(hx + pad * cw);
        for (int c = c0; c <= c1; ++c) {
            // The segment's y range over this column only, so that a long edge enters the
            // cells along it rather than those of its bounding box.
            double ya = ly, yb = hy;
            if (a.x != b.x) {
                const double xa = std::max(lx, x0 + (c - pad) * cw);
                const double xb = std::min(hx, x0 + (c + 1 + pad) * cw);
                const double slope = (b.y - a.y) / (b.x - a.x);
                const double ta = a.y + (xa - a.x) * slope, tb = a.y + (xb - a.x) * slope;
                ya = std::max(ly, std::min(ta, tb));
                yb = std::min(hy, std::max(ta, tb));
            }
            const int r0 = row(ya - pad * ch), r1 = row(yb + pad * ch);
            for (int r = r0; r <= r1; ++r) entries.push_back({r * nx + c, k});
        }
    }
    std::sort(entries.begin(), entries.end());
    for (size_t i = 0, j = 0; i < entries.size(); i = j) {
        while (j < entries.size() && entries[j].first == entries[i].first) ++j;
        for (size_t u = i; u < j; ++u)
            for (size_t v = u + 1; v < j; ++v) {
                const int e = entries[u].second, f = entries[v].second;
                if (EdgesCross(p, e, f)) return true;
            }
    }
    return false;
}

// The remaining vertices, for the search for one in a triangle: a k-d tree over the points that
// counts the remaining ones in each node, so that the search skips emptied parts of the plane.
// Points with an infinite coordinate are searched one by one; those with one that is not a
// number lie in no triangle (Cross2 of them is not a number) and are left out.
class VertexTree {
  public:
    VertexTree(const std::vector<Point2>& pts, const std::vector<int>& ring, double margin)
        : pts_(pts), margin_(margin), leaf_(pts.size(), -1), gone_(pts.size(), 0) {
        for (int v : ring) {
            if (Finite(pts[v]))
                ids_.push_back(v);
            else if (!std::isnan(pts[v].x) && !std::isnan(pts[v].y))
                wild_.push_back(v);
        }
        if (ids_.empty()) return;
        nodes_.push_back({0, 0, 0, 0, 0, 0, -1, -1, 0});
        Fill(0, 0, static_cast<int>(ids_.size()));
    }

    void Remove(int v) {
        gone_[v] = 1;
        for (int node = leaf_[v]; node >= 0; node = nodes_[node].parent) --nodes_[node].count;
    }

    // A remaining vertex other than ia, ib, ic and not at their points in the closed triangle
    // (ia, ib, ic), counter-clockwise, by the tests of the first one in ring order; -1 if there
    // is none.
    int Find(int ia, int ib, int ic) const {
        const Point2 &a = pts_[ia], &b = pts_[ib], &c = pts_[ic];
        auto inside = [&](int k) {
            if (gone_[k] || k == ia || k == ib || k == ic) return false;
            const Point2& q = pts_[k];
            if ((q.x == a.x && q.y == a.y) || (q.x == b.x && q.y == b.y) ||
                (q.x == c.x && q.y == c.y))
                return false;
            return Cross2(a, b, q) >= 0 && Cross2(b, c, q) >= 0 && Cross2(c, a, q) >= 0;
        };
        for (int k : wild_)
            if (inside(k)) return k;
        if (nodes_.empty()) return -1;
        // The bound on a box holds for a triangle of finite points only.
        const bool prune = Finite(a) && Finite(b) && Finite(c);
        const Side sides[3] = {Side(a, b), Side(b, c), Side(c, a)};
        stack_.assign(1, 0);
        while (!stack_.empty()) {
            const Node& node = nodes_[stack_.back()];
            stack_.pop_back();
            if (node.count == 0 ||
                (prune && (sides[0].Outside(node, margin_) || sides[1].Outside(node, margin_) ||
                           sides[2].Outside(node, margin_))))
                continue;
            if (node.left >= 0) {
                stack_.push_back(node.left);
                stack_.push_back(node.left + 1);
                continue;
            }
            for (int i = node.lo; i < node.hi; ++i)
                if (inside(ids_[i])) return ids_[i];
        }
        return -1;
    }

  private:
    struct Node {
        double cx, cy, hx, hy;  // centre and half sizes of the box of its points
        int lo, hi;             // its points, ids_[lo, hi)
        int left, parent;       // children at left and left + 1; -1 in a leaf
        int count;              // remaining points
    };

    void Fill(int self, int lo, int hi) {
        double x0 = pts_[ids_[lo]].x, x1 = x0, y0 = pts_[ids_[lo]].y, y1 = y0;
        for (int i = lo; i < hi; ++i) {
            const Point2& q = pts_[ids_[i]];
            x0 = std::min(x0, q.x), x1 = std::max(x1, q.x);
            y0 = std::min(y0, q.y), y1 = std::max(y1, q.y);
        }
        Node& node = nodes_[self];
        node.cx = 0.5 * (x0 + x1);
        node.cy = 0.5 * (y0 + y1);
        node.hx = std::max(x1 - node.cx, node.cx - x0);
        node.hy = std::max(y1 - node.cy, node.cy - y0);
        node.lo = lo;
        node.hi = hi;
        node.count = hi - lo;
        if (hi - lo <= 8) {
            for (int i = lo; i < hi; ++i) leaf_[ids_[i]] = self;
            return;
        }
        const int mid = lo + (hi - lo) / 2;
        const bool byX = x1 - x0 >= y1 - y0;
        std::nth_element(
            ids_.begin() + lo, ids_.begin() + mid, ids_.begin() + hi,
            [&](int u, int v) { return byX ? pts_[u].x < pts_[v].x : pts_[u].y < pts_[v].y; });
        const int left = static_cast<int>(nodes_.size());
        nodes_[self].left = left;
        nodes_.push_back({0, 0, 0, 0, 0, 0, -1, self, 0});
        nodes_.push_back({0, 0, 0, 0, 0, 0, -1, self, 0});
        Fill(left, lo, mid);
        Fill(left + 1, mid, hi);
    }

    // A triangle's side u -> v. Cross2(u, v, q) is affine in q: where its largest value over a
    // box, at a corner, lies below zero by more than the rounding of it or of Cross2 (margin),
    // Cross2(u, v, q) >= 0 fails for every point q in the box.
    struct Side {
        Side(const Point2& u, const Point2& v)
            : ux(u.x), uy(u.y), dx(v.x - u.x), dy(v.y - u.y), ax(std::abs(dx)), ay(std::abs(dy)) {}
        bool Outside(const Node& n, double margin) const {
            return dx * (n.cy - uy) - dy * (n.cx - ux) + ax * n.hy + ay * n.hx < -margin;
        }
        double ux, uy, dx, dy, ax, ay;
    };

    const std::vector<Point2>& pts_;
    double margin_;
    std::vector<int> ids_, wild_;
    std::vector<int> leaf_;  // the leaf holding each point of the tree
    std::vector<char> gone_;
    std::vector<Node> nodes_;
    mutable std::vector<int> stack_;
};

}  // namespace

Vec3 PolygonNormal(const std::vector<Vec3>& outline) {
    if (outline.size() < 3) return Vec3(0.0);
    const double size = Extent(outline);
    if (size == 0.0) return Vec3(0.0);
    const Vec3 newell = NewellNormal(outline);
    const double newellLength = glm::length(newell);
    if (newellLength <= kRoundoff * size * size) return Vec3(0.0);
    const Vec3 first = glm::cross(outline[1] - outline[0], outline[2] - outline[0]);
    const double firstLength = glm::length(first);
    if (firstLength > 1e-9 * size * size) return first / firstLength;
    return newell / newellLength;
}

bool IsDegenerateTriangle(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double size = std::max({glm::length(b - a), glm::length(c - a), glm::length(c - b)});
    if (size == 0.0) return true;
    return glm::length(glm::cross(b - a, c - a)) <= kRoundoff * size * size;
}

bool TriangulatePolygon(const std::vector<Vec3>& outline, const Vec3& normal,
                        std::vector<std::array<int, 3>>* triangles) {
    triangles->clear();
    // Project onto the plane of the dominant normal axis, keeping the winding counter-clockwise.
    int axis = 0;
    for (int i = 1; i < 3; ++i)
        if (std::abs(normal[i]) > std::abs(normal[axis])) axis = i;
    const int ua = (axis + 1) % 3, va = (axis + 2) % 3;
    const Vec3 newell = NewellNormal(outline);
    const bool flip = newell[axis] < 0.0;
    const double size = Extent(outline);
    const double eps = kRoundoff * size * size;

    auto project = [&](const Vec3& v) { return Point2{v[ua], flip ? -v[va] : v[va]}; };
    if (outline.size() == 3) {
        // Most polygons are triangles: the tests below without their working lists (a flat
        // corner or a repeated vertex leaves nothing; the last test rules out the rest).
        const Point2 t[3] = {project(outline[0]), project(outline[1]), project(outline[2])};
        for (int i = 0; i < 3; ++i) {
            const Point2 &a = t[(i + 2) % 3], &b = t[i], &c = t[(i + 1) % 3];
            if ((a.x == b.x && a.y == b.y) || std::abs(Cross2(a, b, c)) <= eps) return false;
        }
        if (Cross2(t[0], t[1], t[2]) > eps) triangles->push_back({0, 1, 2});
        return !triangles->empty();
    }
    if (outline.size() < 3) return false;

    // The ring as a linked list over the original indices. The steps below scan it from its
    // smallest remaining index in ascending order, the order of the ring's vertices.
    const int n = static_cast<int>(outline.size());
    std::vector<Point2> pts(outline.size());
    std::vector<int> prev(outline.size()), next(outline.size());
    for (int i = 0; i < n; ++i) {
        pts[i] = project(outline[i]);
        prev[i] = (i + n - 1) % n;
        next[i] = (i + 1) % n;
    }
    int count = n;
    auto unlink = [&](int v) {
        next[prev[v]] = next[v];
        prev[next[v]] = prev[v];
        prev[v] = next[v] = -1;
        --count;
    };
    // Min-heaps of vertex indices; entries that no longer apply are skipped when they surface.
    auto push = [](std::vector<int>* heap, int v) {
        heap->push_back(v);
        std::push_heap(heap->begin(), heap->end(), std::greater<int>());
    };
    auto pop = [](std::vector<int>* heap) {
        std::pop_heap(heap->begin(), heap->end(), std::greater<int>());
        heap->pop_back();
    };

    // Drop repeated and collinear vertices; they add no area. One at a time, the first flat one
    // in ring order: a removal changes only its two neighbours' corners, so a heap of the flat
    // vertices gives the one a rescan from the start would find.
    auto flat = [&](int i) {
        const Point2 &a = pts[prev[i]], &b = pts[i], &c = pts[next[i]];
        const bool same = a.x == b.x && a.y == b.y;
        return same || std::abs(Cross2(a, b, c)) <= eps;
    };
    // `onRemove(v)` is told of each vertex removed; returns how many were.
    // Removes the vertices `droppable` says may go, smallest first; `onRemove(v)` is told of
    // each. Returns how many went.
    auto dropFlat = [&](std::vector<int>* heap, const auto& droppable, const auto& onRemove) {
        int dropped = 0;
        while (count >= 3 && !heap->empty()) {
            const int v = heap->front();
            pop(heap);
            if (next[v] < 0 || !droppable(v)) continue;
            const int a = prev[v], c = next[v];
            unlink(v);
            onRemove(v);
            ++dropped;
            if (droppable(a)) push(heap, a);
            if (droppable(c)) push(heap, c);
        }
        return dropped;
    };
    std::vector<int> heap;
    for (int i = 0; i < n; ++i)
        if (flat(i)) heap.push_back(i);  // ascending, so already a heap
    // A reflex spike (a -> b -> back towards a) is collinear too, and goes with the rest.
    dropFlat(&heap, flat, [](int) {});
    if (count < 3) return false;

    std::vector<int> ring;
    ring.reserve(count);
    int first = 0;
    while (next[first] < 0) ++first;
    for (int v = first; ring.empty() || v != first; v = next[v]) ring.push_back(v);
    // A self-crossing outline has no overlap-free triangulation.
    {
        std::vector<Point2> loop(ring.size());
        for (size_t i = 0; i < ring.size(); ++i) loop[i] = pts[ring[i]];
        if (InfiniteEdgesCross(loop) || CollinearEdgesCross(loop)) return false;
        const SweepResult sweep = SweepForCrossings(loop);
        if (sweep == SweepResult::kCrossing) return false;
        if (sweep == SweepResult::kUnsure && GridFindsCrossing(loop)) return false;
    }

    // Ear clipping: each round clips the first ear in ring order, a convex corner whose triangle
    // holds no other remaining vertex. What a vertex was found to be lasts until its neighbours
    // change (its corner) or, when a vertex in its triangle was found, until that one goes
    // (vertices only ever go), so only those vertices are looked at again, smallest first.
    // Written as the test for a flat or reflex corner fails, so that a corner that is not a
    // number counts as convex, as it always has.
    auto convex = [&](int v) { return !(Cross2(pts[prev[v]], pts[v], pts[next[v]]) <= eps); };
    VertexTree remaining(pts, ring, eps + 1e-290);
    heap = ring;  // ascending, so already a heap
    std::vector<char> queued(outline.size(), 0);
    for (int v : ring) queued[v] = 1;
    // The vertices blocked by each vertex, as doubly linked lists.
    std::vector<int> blocker(outline.size(), -1), blocked(outline.size(), -1);
    std::vector<int> blockedPrev(outline.size(), -1), blockedNext(outline.size(), -1);
    auto requeue = [&](int v) {
        if (const int k = blocker[v]; k >= 0) {
            const int p = blockedPrev[v], q = blockedNext[v];
            (p >= 0 ? blockedNext[p] : blocked[k]) = q;
            if (q >= 0) blockedPrev[q] = p;
            blocker[v] = -1;
        }
        if (!queued[v]) {
            queued[v] = 1;
            push(&heap, v);
        }
    };
    int last = ring[0];
    // No ear left, but clipping can leave corners flat within the tolerance (the inner circle
    // of a fine star): they add no area, so they go as at the start, and every corner left is
    // looked at again. False when there were none: the outline has no ear at all.
    // Only corners that lie between their neighbours go: a spike that doubles back is flat too,
    // but taking it out of an outline that touches itself would lay triangles over others.
    auto between = [&](int v) {
        const Point2 &a = pts[prev[v]], &b = pts[v], &c = pts[next[v]];
        return (a.x - b.x) * (c.x - b.x) + (a.y - b.y) * (c.y - b.y) < 0.0;
    };
    auto flatBetween = [&](int v) { return flat(v) && between(v); };
    auto dropFlatCorners = [&]() {
        std::vector<int> flats;
        for (int v = next[last];; v = next[v]) {
            if (flatBetween(v)) push(&flats, v);
            if (v == last) break;
        }
        const int dropped = dropFlat(&flats, flatBetween, [&](int v) {
            remaining.Remove(v);
            while (blocked[v] >= 0) requeue(blocked[v]);
            if (v == last) last = -1;
        });
        if (dropped == 0 || count < 3) return false;
        if (last < 0) last = 0;
        while (next[last] < 0) last = (last + 1) % n;
        for (int v = next[last];; v = next[v]) {
            requeue(v);
            if (v == last) break;
        }
        return true;
    };
    // Going on past a stall is sure only for a simple outline; one that touches itself (which
    // the crossing test lets through) could be laid over twice: the triangles must then cover
    // the outline's area, or the outline is refused with the triangles it had at the stall.
    size_t atStall = 0;
    bool stalled = false;
    auto covered = [&]() {
        if (!stalled) return true;
        double outline2 = 0.0, sum = 0.0;
        for (int i = 0; i < n; ++i) outline2 += Cross2(Point2{0, 0}, pts[i], pts[(i + 1) % n]);
        for (const auto& t : *triangles) sum += std::abs(Cross2(pts[t[0]], pts[t[1]], pts[t[2]]));
        if (std::abs(sum - std::abs(outline2)) <= 1e-6 * std::abs(outline2)) return true;
        triangles->resize(atStall);
        return false;
    };
    while (count > 3) {
        if (heap.empty()) {
            if (!stalled) atStall = triangles->size();
            stalled = true;
            if (!dropFlatCorners()) {
                if (count < 3 && covered()) return !triangles->empty();
                triangles->resize(atStall);
                return false;
            }
        }
        const int v = heap.front();
        pop(&heap);
        queued[v] = 0;
        if (next[v] < 0 || !convex(v)) continue;  // gone, or a reflex or flat corner
        const int a = prev[v], c = next[v];
        if (const int k = remaining.Find(a, v, c); k >= 0) {
            blocker[v] = k;
            blockedPrev[v] = -1;
            blockedNext[v] = blocked[k];
            if (blocked[k] >= 0) blockedPrev[blocked[k]] = v;
            blocked[k] = v;
            continue;
        }
        triangles->push_back({a, v, c});
        unlink(v);
        remaining.Remove(v);
        while (blocked[v] >= 0) requeue(blocked[v]);
        requeue(a);
        requeue(c);
        last = a;
    }
    std::array<int, 3> rest = {last, next[last], next[next[last]]};
    std::sort(rest.begin(), rest.end());
    if (Cross2(pts[rest[0]], pts[rest[1]], pts[rest[2]]) > eps) triangles->push_back(rest);
    return covered() && !triangles->empty();
}

}  // namespace sfft
