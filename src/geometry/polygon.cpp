#include "geometry/polygon.h"

#include <cmath>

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

}  // namespace

Vec3 PolygonNormal(const std::vector<Vec3>& outline) {
    if (outline.size() < 3) return Vec3(0.0);
    const double size = Extent(outline);
    if (size == 0.0) return Vec3(0.0);
    const Vec3 newell = NewellNormal(outline);
    const double newellLength = glm::length(newell);
    if (newellLength <= 1e-12 * size * size) return Vec3(0.0);
    const Vec3 first = glm::cross(outline[1] - outline[0], outline[2] - outline[0]);
    const double firstLength = glm::length(first);
    if (firstLength > 1e-9 * size * size) return first / firstLength;
    return newell / newellLength;
}

bool IsDegenerateTriangle(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double size = std::max({glm::length(b - a), glm::length(c - a), glm::length(c - b)});
    if (size == 0.0) return true;
    return glm::length(glm::cross(b - a, c - a)) <= 1e-12 * size * size;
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
    const double eps = 1e-12 * size * size;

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

    std::vector<int> ring;
    std::vector<Point2> pts(outline.size());
    for (size_t i = 0; i < outline.size(); ++i) {
        pts[i] = project(outline[i]);
        ring.push_back(static_cast<int>(i));
    }
    // Drop repeated and collinear vertices; they add no area.
    bool changed = true;
    while (changed && ring.size() >= 3) {
        changed = false;
        for (size_t i = 0; i < ring.size() && ring.size() >= 3; ++i) {
            const Point2& a = pts[ring[(i + ring.size() - 1) % ring.size()]];
            const Point2& b = pts[ring[i]];
            const Point2& c = pts[ring[(i + 1) % ring.size()]];
            const bool same = a.x == b.x && a.y == b.y;
            if (same || std::abs(Cross2(a, b, c)) <= eps) {
                // Keep a reflex spike (a -> b -> back towards a) out: it is collinear too.
                ring.erase(ring.begin() + static_cast<long>(i));
                changed = true;
                break;
            }
        }
    }
    if (ring.size() < 3) return false;
    // A self-crossing outline has no overlap-free triangulation.
    for (size_t i = 0; i < ring.size(); ++i)
        for (size_t j = i + 2; j < ring.size(); ++j) {
            if (i == 0 && j == ring.size() - 1) continue;
            if (SegmentsCross(pts[ring[i]], pts[ring[(i + 1) % ring.size()]], pts[ring[j]],
                              pts[ring[(j + 1) % ring.size()]]))
                return false;
        }
    // Ear clipping.
    size_t guard = 0;
    while (ring.size() > 3) {
        bool clipped = false;
        for (size_t i = 0; i < ring.size(); ++i) {
            const int ia = ring[(i + ring.size() - 1) % ring.size()];
            const int ib = ring[i];
            const int ic = ring[(i + 1) % ring.size()];
            const Point2 &a = pts[ia], &b = pts[ib], &c = pts[ic];
            if (Cross2(a, b, c) <= eps) continue;  // reflex or flat corner
            bool empty = true;
            for (int k : ring) {
                if (k == ia || k == ib || k == ic) continue;
                const Point2& p = pts[k];
                if ((p.x == a.x && p.y == a.y) || (p.x == b.x && p.y == b.y) ||
                    (p.x == c.x && p.y == c.y))
                    continue;
                if (Cross2(a, b, p) >= 0 && Cross2(b, c, p) >= 0 && Cross2(c, a, p) >= 0) {
                    empty = false;
                    break;
                }
            }
            if (!empty) continue;
            triangles->push_back({ia, ib, ic});
            ring.erase(ring.begin() + static_cast<long>(i));
            clipped = true;
            break;
        }
        if (!clipped || ++guard > outline.size() * outline.size()) return false;
    }
    if (Cross2(pts[ring[0]], pts[ring[1]], pts[ring[2]]) > eps)
        triangles->push_back({ring[0], ring[1], ring[2]});
    return !triangles->empty();
}

}  // namespace sfft
