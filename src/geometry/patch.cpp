#include "geometry/patch.h"

#include <algorithm>
#include <cmath>
#include <glm/vec2.hpp>
#include <limits>

#include "util/roundoff.h"

namespace sfft {

namespace {

using Net = std::array<Vec3, 16>;

// The Bezier points of the Catmull-Rom segment from b to c between neighbours a and d. The
// segment's end tangents are (c - a) / 2 and (d - b) / 2; a cubic Bezier's are 3 (b1 - b0) and
// 3 (b3 - b2).
std::array<Vec3, 4> CatmullRomBezier(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    return {b, b + (c - a) / 6.0, c - (d - b) / 6.0, c};
}

// Cubic Bernstein polynomials at t, and their derivatives.
void Bernstein(double t, double b[4], double db[4]) {
    const double s = 1.0 - t;
    b[0] = s * s * s;
    b[1] = 3.0 * t * s * s;
    b[2] = 3.0 * t * t * s;
    b[3] = t * t * t;
    db[0] = -3.0 * s * s;
    db[1] = 3.0 * s * (s - 2.0 * t);
    db[2] = 3.0 * t * (2.0 * s - t);
    db[3] = 3.0 * t * t;
}

void EvalNet(const Net& net, double u, double v, Vec3* p, Vec3* pu, Vec3* pv) {
    double bu[4], dbu[4], bv[4], dbv[4];
    Bernstein(u, bu, dbu);
    Bernstein(v, bv, dbv);
    *p = *pu = *pv = Vec3(0.0);
    for (int j = 0; j < 4; ++j) {
        Vec3 row(0.0), rowDu(0.0);
        for (int i = 0; i < 4; ++i) {
            row += bu[i] * net[4 * j + i];
            rowDu += dbu[i] * net[4 * j + i];
        }
        *p += bv[j] * row;
        *pu += bv[j] * rowDu;
        *pv += dbv[j] * row;
    }
}

double MaxAbs(const Vec3& a) {
    return std::max({std::abs(a.x), std::abs(a.y), std::abs(a.z)});
}

Bounds3 NetBounds(const Net& net) {
    Bounds3 b;
    for (const Vec3& q : net) b.Extend(q);
    return b;
}

// Halves a net at the middle of u (stride 1) or of v (stride 4) by de Casteljau's construction.
void Split(const Net& n, int stride, Net* lo, Net* hi) {
    for (int k = 0; k < 4; ++k) {
        const int o = (stride == 1) ? 4 * k : k;
        const Vec3 p[4] = {n[o], n[o + stride], n[o + 2 * stride], n[o + 3 * stride]};
        const Vec3 a = 0.5 * (p[0] + p[1]), b = 0.5 * (p[1] + p[2]), c = 0.5 * (p[2] + p[3]);
        const Vec3 ab = 0.5 * (a + b), bc = 0.5 * (b + c), mid = 0.5 * (ab + bc);
        const Vec3 left[4] = {p[0], a, ab, mid}, right[4] = {mid, bc, c, p[3]};
        for (int i = 0; i < 4; ++i) {
            (*lo)[o + i * stride] = left[i];
            (*hi)[o + i * stride] = right[i];
        }
    }
}

double Cross(const glm::dvec2& a, const glm::dvec2& b) {
    return a.x * b.y - a.y * b.x;
}

// The (x, y) parts of the net's differences along u and along v; three times them bound the
// partial derivatives over the net's parameter square (hull of the derivative's net).
using Differences = std::array<glm::dvec2, 12>;

void NetDifferences(const Net& n, Differences* du, Differences* dv) {
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 3; ++i) {
            (*du)[3 * j + i] = glm::dvec2(n[4 * j + i + 1] - n[4 * j + i]);
            (*dv)[4 * i + j] = glm::dvec2(n[4 * (i + 1) + j] - n[4 * i + j]);
        }
    }
}

// True when the net's (x, y) projection is one-to-one, so it holds at most one root of
// x = y = 0. For points p, q of the cell, F(q) - F(p) = du * a + dv * b, where a lies in the
// hull of the u differences of the net and b in that of the v differences (mean value
// theorem). If every cross product of a u difference with a v difference has the same strict
// sign, cross(a, b) does too (it is bilinear), and du * a + dv * b = 0 forces du = dv = 0.
bool Injective(const Differences& du, const Differences& dv) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const glm::dvec2& a : du) {
        for (const glm::dvec2& b : dv) {
            const double c = Cross(a, b);
            lo = std::min(lo, c);
            hi = std::max(hi, c);
        }
        if (lo <= 0.0 && hi >= 0.0) return false;
    }
    return true;
}

// True when the origin lies farther than eps outside the hull of the net's (x, y) points: they
// fit in a cone of less than half a turn, grown point by point. The axis box alone fails where
// a cell projects to a thin slanted sliver: beside a tangent ray, or along a collapsed edge.
bool Separated(const Net& n, double eps) {
    glm::dvec2 lo(n[0]), hi = lo;
    if (glm::length(lo) <= eps) return false;
    for (int k = 1; k < 16; ++k) {
        const glm::dvec2 p(n[k]);
        if (Cross(lo, p) >= 0.0 && Cross(p, hi) >= 0.0 && glm::dot(p, lo) + glm::dot(p, hi) > 0.0)
            continue;
        if (Cross(hi, p) > 0.0 && Cross(lo, p) > 0.0)
            hi = p;
        else if (Cross(p, lo) > 0.0 && Cross(p, hi) > 0.0)
            lo = p;
        else
            return false;
    }
    const glm::dvec2 axis = glm::normalize(glm::normalize(lo) + glm::normalize(hi));
    for (const Vec3& q : n)
        if (glm::dot(axis, glm::dvec2(q)) <= eps) return false;
    return true;
}

// Interval Newton (Krawczyk) exclusion, in the net's own parameters s = (s0, s1) in [0, 1]^2:
// every root lies in K = N + (I - Y J) ([0, 1]^2 - m), with m the centre, Y = F'(m)^-1,
// N = m - Y F(m) the Newton point and J the interval Jacobian from the differences. When K
// misses the square widened by `margin`, the net holds no root. This clears the cells beside
// an ill-conditioned root, which come within the bounds' slack of the ray. F(m) is taken as
// uncertain by `noise`, so that rounding cannot exclude a root (nor a ray along the surface).
bool Excluded(const Net& n, const Differences& du, const Differences& dv, double margin,
              double noise) {
    Vec3 q, qs, qt;
    EvalNet(n, 0.5, 0.5, &q, &qs, &qt);
    const double det = qs.x * qt.y - qt.x * qs.y;
    if (!(std::abs(det) > 0.0)) return false;
    const double y[2][2] = {{qt.y / det, -qt.x / det}, {-qs.y / det, qs.x / det}};
    // J[k][j] = [lo, hi] of component k of the derivative along parameter j.
    double lo[2][2], hi[2][2];
    for (int j = 0; j < 2; ++j) {
        const Differences& d = (j == 0) ? du : dv;
        for (int k = 0; k < 2; ++k) {
            lo[k][j] = std::numeric_limits<double>::infinity();
            hi[k][j] = -lo[k][j];
            for (const glm::dvec2& e : d) {
                lo[k][j] = std::min(lo[k][j], 3.0 * e[k]);
                hi[k][j] = std::max(hi[k][j], 3.0 * e[k]);
            }
        }
    }
    for (int i = 0; i < 2; ++i) {
        const double newton = 0.5 - (y[i][0] * q.x + y[i][1] * q.y);
        double radius = (std::abs(y[i][0]) + std::abs(y[i][1])) * noise;
        for (int j = 0; j < 2; ++j) {
            double mlo = (i == j) ? 1.0 : 0.0, mhi = mlo;
            for (int k = 0; k < 2; ++k) {
                const double a = y[i][k] * lo[k][j], b = y[i][k] * hi[k][j];
                mlo -= std::max(a, b);
                mhi -= std::min(a, b);
            }
            radius += 0.5 * std::max(std::abs(mlo), std::abs(mhi));
        }
        if (newton - radius > 1.0 + margin || newton + radius < -margin) return true;
    }
    return false;
}

// Tolerances of the search, relative to the size of the problem in the ray frame (whose
// rounding errors are ~1e-16 of it) and to the unit parameter square.
constexpr double kRelEps = 1e-12;    // spatial slack of the bounds
constexpr double kRelNoise = 2e-15;  // bound on the rounding noise of a point's distance
constexpr double kMargin = 1e-10;    // parameter slack of a cell (and of [0, 1]) for a root
// Where Newton cannot settle (a ray tangent to the surface, a collapsed edge) and nothing
// excludes a root, cells this small are taken as hits: the ray passes within their size.
constexpr double kLeafSize = 1.0 / (1 << 24);
constexpr double kSelfRadius = 1e-7;  // parameter radius of the start point skipped with `from`
// With `from`, no hits nearer than this times the patch size either: a ray leaving the surface
// tangentially stays within the slack of it for about sqrt(2 slack / curvature).
constexpr double kSelfDistance = 1e-5;
// Roots this close are one: found from two neighbouring cells, or adjacent leaves along a
// tangent ray's contact.
constexpr double kMergeUv = 2 * kLeafSize;
constexpr double kNewtonStep = 1e-12;
constexpr int kNewtonIterations = 24;
// Caps degenerate cases, where the ray runs within the slack of a whole curve of parameters:
// a ray lying in a flat patch, or grazing a collapsed edge.
constexpr int kMaxCells = 1 << 14;

// Subdivision of the net expressed in the ray's frame (x, y across the ray, z = t along it),
// nearest cells first. A cell is dropped when the hull of its net misses the ray or interval
// Newton excludes a root; it is settled when its projection is one-to-one and Newton's method
// converges inside it; otherwise it is split, down to leaves. The hulls are exact and the
// exclusion allows for rounding, so no root is lost.
class Search {
  public:
    Search(const Patch& patch, const Ray& ray, double tMin, double tMax, const PatchHit* from,
           bool all)
        : tFar_(tMax), from_(from), all_(all) {
        // Orthonormal basis around the direction (Duff et al., JCGT 2017).
        const Vec3& d = ray.dir;
        const double sign = std::copysign(1.0, d.z), a = -1.0 / (sign + d.z), b = d.x * d.y * a;
        const Vec3 e1(1.0 + sign * d.x * d.x * a, sign * b, -sign * d.x);
        const Vec3 e2(b, sign + d.y * d.y * a, -d.y);
        double size = 0.0;
        for (int k = 0; k < 16; ++k) {
            const Vec3 q = patch.net[k] - ray.org;
            frame_[k] = Vec3(glm::dot(q, e1), glm::dot(q, e2), glm::dot(q, d));
            size = std::max(size, MaxAbs(frame_[k]));
        }
        eps_ = kRelEps * size;
        noise_ = kRelNoise * size;
        const Bounds3 box = NetBounds(patch.net);
        const Vec3 extent = box.upper - box.lower;
        tMin_ =
            from ? std::max(tMin, kSelfDistance * std::max({extent.x, extent.y, extent.z})) : tMin;
        const Cell root{frame_, NetBounds(frame_), 0.0, 0.0, 1.0};
        if (!Culled(root)) Visit(root);
    }

    std::vector<PatchHit> roots;  // normals not yet set

  private:
    struct Cell {
        Net net;
        Bounds3 box;
        double u0, v0, size;
    };

    bool Culled(const Cell& c) const {
        const Bounds3& b = c.box;
        return b.lower.x > eps_ || b.upper.x < -eps_ || b.lower.y > eps_ || b.upper.y < -eps_ ||
               b.upper.z < tMin_ - eps_ || b.lower.z > tFar_ + eps_ || Separated(c.net, eps_);
    }

    void Visit(const Cell& c) {
        if (--budget_ < 0) return;
        const double half = 0.5 * c.size;
        Differences du, dv;
        NetDifferences(c.net, &du, &dv);
        if (Excluded(c.net, du, dv, kMargin / c.size, noise_)) return;
        // A leaf reports the root Newton finds next to it (beside an ill-conditioned root,
        // the one its neighbour reports), else its centre (a tangent touch).
        const bool leaf = c.size <= kLeafSize;
        if (leaf || Injective(du, dv)) {
            const double reach = leaf ? 2.0 * c.size : half + kMargin;
            double u = c.u0 + half, v = c.v0 + half;
            if (Newton(&u, &v) && std::abs(u - c.u0 - half) <= reach &&
                std::abs(v - c.v0 - half) <= reach) {
                Record(u, v);
                return;
            }
            if (leaf) {
                Record(c.u0 + half, c.v0 + half);
                return;
            }
        }
        std::array<Cell, 4> kids;
        Net lo, hi;
        Split(c.net, 1, &lo, &hi);
        Split(lo, 4, &kids[0].net, &kids[2].net);
        Split(hi, 4, &kids[1].net, &kids[3].net);
        std::array<int, 4> order = {0, 1, 2, 3};
        for (int k = 0; k < 4; ++k) {
            kids[k].box = NetBounds(kids[k].net);
            kids[k].u0 = c.u0 + (k & 1) * half;
            kids[k].v0 = c.v0 + (k >> 1) * half;
            kids[k].size = half;
        }
        // Nearest first, so that a hit found early prunes the rest.
        std::sort(order.begin(), order.end(),
                  [&](int a, int b) { return kids[a].box.lower.z < kids[b].box.lower.z; });
        for (int k : order)
            if (!Culled(kids[k])) Visit(kids[k]);
    }

    // Newton's method on x(u, v) = y(u, v) = 0 of the whole patch. Where the ray grazes the
    // surface, rounding makes the steps noisy; it also stops once they no longer shrink with
    // the ray within rounding noise of the surface.
    bool Newton(double* u, double* v) const {
        double previous = std::numeric_limits<double>::infinity();
        for (int it = 0; it < kNewtonIterations; ++it) {
            Vec3 q, qu, qv;
            EvalNet(frame_, *u, *v, &q, &qu, &qv);
            const double det = qu.x * qv.y - qv.x * qu.y;
            const double du = (q.x * qv.y - qv.x * q.y) / det;
            const double dv = (qu.x * q.y - q.x * qu.y) / det;
            *u -= du;
            *v -= dv;
            // Also rejects the NaN of a singular Jacobian.
            if (!(std::abs(*u - 0.5) <= 1.0 && std::abs(*v - 0.5) <= 1.0)) return false;
            const double step = std::max(std::abs(du), std::abs(dv));
            if (step <= kNewtonStep) return true;
            if (std::hypot(q.x, q.y) <= noise_ && step >= 0.5 * previous) return true;
            previous = step;
        }
        return false;
    }

    void Record(double u, double v) {
        Vec3 q, qu, qv;
        EvalNet(frame_, u, v, &q, &qu, &qv);
        if (!(q.z > tMin_ && q.z < tFar_)) return;
        u = std::clamp(u, 0.0, 1.0);
        v = std::clamp(v, 0.0, 1.0);
        // The start point itself, even where leaving almost tangentially pushes it past tMin.
        if (from_ && std::abs(u - from_->u) <= kSelfRadius && std::abs(v - from_->v) <= kSelfRadius)
            return;
        if (!all_) {
            // From now on only hits nearer by more than the slack count.
            roots.clear();
            tFar_ = q.z - 2.0 * eps_;
        }
        roots.push_back({q.z, u, v, Vec3(0.0)});
    }

    Net frame_;
    double eps_, noise_;
    double tMin_, tFar_;
    const PatchHit* from_;
    bool all_;
    int budget_ = kMaxCells;
};

}  // namespace

// The Coons patch (sff.md §12) with blend h(t) = 3t^2 - 2t^3 is
//   S(u,v) = (1 - h(v)) A(u) + h(v) B(u) + (1 - h(u)) C(v) + h(u) D(v)
//            - sum over the corners of (1 - h or h)(u) (1 - h or h)(v) corner,
// with the boundary curves A = S(., 0), B = S(., 1), C = S(0, .), D = S(1, .). In the cubic
// Bernstein basis h has the coefficients (0, 0, 1, 1) and 1 - h has (1, 1, 0, 0), so each
// product of a curve in one variable with a blend in the other is a tensor Bezier patch, and
// the sum has the control points
//   b[i][j] = (j < 2 ? A[i] : B[i]) + (i < 2 ? C[j] : D[j]) - corner(i < 2 ? 0 : 1, j < 2 ? 0 : 1)
// where A[i] ... are the curves' Bezier points. The boundary rows and columns reproduce the
// curves, and each inner point is the zero-twist b[i][0] + b[0][j] - b[0][0] of its corner.
// The boundary is copied from the curves rather than summed, so that two patches sharing a
// boundary curve evaluate it bit for bit alike.
Patch MakePatch(const std::array<Vec3, 12>& q) {
    const std::array<Vec3, 4> a = CatmullRomBezier(q[2], q[3], q[4], q[5]);
    const std::array<Vec3, 4> b = CatmullRomBezier(q[6], q[7], q[8], q[9]);
    const std::array<Vec3, 4> c = CatmullRomBezier(q[0], q[3], q[7], q[10]);
    const std::array<Vec3, 4> d = CatmullRomBezier(q[1], q[4], q[8], q[11]);
    const Vec3 corner[2][2] = {{q[3], q[7]}, {q[4], q[8]}};  // [u side][v side]
    Patch p;
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
            Vec3& n = p.net[4 * j + i];
            if (j == 0 || j == 3)
                n = (j == 0) ? a[i] : b[i];
            else if (i == 0 || i == 3)
                n = (i == 0) ? c[j] : d[j];
            else
                n = (j < 2 ? a[i] : b[i]) + (i < 2 ? c[j] : d[j]) - corner[i / 2][j / 2];
        }
    }
    return p;
}

Vec3 PatchPoint(const Patch& p, double u, double v) {
    Vec3 s, su, sv;
    EvalNet(p.net, u, v, &s, &su, &sv);
    return s;
}

void PatchDerivatives(const Patch& p, double u, double v, Vec3* dpdu, Vec3* dpdv) {
    Vec3 s;
    EvalNet(p.net, u, v, &s, dpdu, dpdv);
}

Vec3 PatchNormal(const Patch& p, double u, double v) {
    Vec3 du, dv;
    PatchDerivatives(p, u, v, &du, &dv);
    return PatchNormalFromPartials(p, u, v, du, dv);
}

Vec3 PatchNormalFromPartials(const Patch& p, double u, double v, const Vec3& dpdu,
                             const Vec3& dpdv) {
    // Relative to the partials: near a collapsed edge the cross product falls off linearly.
    constexpr double kParallel = 1e-10;
    constexpr double kInward = 1e-6;  // parameter step towards the centre
    Vec3 n = glm::cross(dpdu, dpdv);
    double length = glm::length(n);
    if (length > kParallel * std::max(glm::dot(dpdu, dpdu), glm::dot(dpdv, dpdv)))
        return n / length;
    Vec3 du, dv;
    PatchDerivatives(p, u + (0.5 - u) * kInward, v + (0.5 - v) * kInward, &du, &dv);
    n = glm::cross(du, dv);
    length = glm::length(n);
    return length > 0.0 ? n / length : Vec3(0.0);
}

Bounds3 PatchBounds(const Patch& p) {
    Bounds3 b = NetBounds(p.net);
    const double pad = kRoundoff * std::max(MaxAbs(b.lower), MaxAbs(b.upper));
    b.lower -= pad;
    b.upper += pad;
    return b;
}

bool IntersectPatch(const Patch& p, const Ray& ray, double tMin, double tMax, PatchHit* hit,
                    const PatchHit* from) {
    Search search(p, ray, tMin, tMax, from, false);
    if (search.roots.empty()) return false;
    *hit = search.roots[0];
    hit->normal = PatchNormal(p, hit->u, hit->v);
    return true;
}

std::vector<PatchHit> IntersectPatchAll(const Patch& p, const Ray& ray, double tMin, double tMax,
                                        const PatchHit* from) {
    Search search(p, ray, tMin, tMax, from, true);
    std::vector<PatchHit>& roots = search.roots;
    std::sort(roots.begin(), roots.end(),
              [](const PatchHit& a, const PatchHit& b) { return a.t < b.t; });
    // A run of mutually adjacent roots becomes its nearest.
    std::vector<PatchHit> hits;
    for (size_t k = 0; k < roots.size(); ++k) {
        if (k > 0 && std::abs(roots[k].u - roots[k - 1].u) <= kMergeUv &&
            std::abs(roots[k].v - roots[k - 1].v) <= kMergeUv)
            continue;
        hits.push_back(roots[k]);
        hits.back().normal = PatchNormal(p, roots[k].u, roots[k].v);
    }
    return hits;
}

}  // namespace sfft
