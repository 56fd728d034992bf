#include "geometry/shapes.h"

#include <algorithm>
#include <cmath>

#include "geometry/triangle.h"

namespace sfft {

namespace {

struct LocalRay {
    Ray ray;
    const Transform* transform = nullptr;
};

// The ray in the primitive's own frame (unchanged without a transformation).
LocalRay ToLocal(const ShapeSet& shapes, const Prim& prim, const Ray& ray) {
    if (prim.transform < 0) return {ray, nullptr};
    const Transform& x = shapes.transforms[prim.transform];
    const Vec3 o = x.fromRender.TransformPoint(ray.org);
    const Vec3 d = x.fromRender.TransformPoint(ray.org + ray.dir) - o;
    return {{o, glm::normalize(d)}, &x};
}

// A distance along the local ray back to one along the render-frame ray.
double ToRenderDistance(const LocalRay& local, const Ray& ray, double t) {
    if (!local.transform) return t;
    const Vec3 p = local.transform->toRender.TransformPoint(local.ray.org + t * local.ray.dir);
    return glm::dot(p - ray.org, ray.dir);
}

Roots QuadricRoots(const ShapeSet& shapes, const Prim& prim, const Ray& ray) {
    switch (prim.kind) {
        case PrimKind::Sphere:
            return SphereRoots(shapes.spheres[prim.index], ray);
        case PrimKind::Box:
            return BoxRoots(shapes.boxes[prim.index], ray);
        default:
            return ConeRoots(shapes.cones[prim.index], ray);
    }
}

Vec3 QuadricNormal(const ShapeSet& shapes, const Prim& prim, const Vec3& p) {
    switch (prim.kind) {
        case PrimKind::Sphere:
            return SphereNormal(shapes.spheres[prim.index], p);
        case PrimKind::Box:
            return BoxNormal(shapes.boxes[prim.index], p);
        default:
            return ConeNormal(shapes.cones[prim.index], p);
    }
}

// The hit a crossing makes on `top`, the primitive the accelerator finds (a group, or the leaf).
Hit HitAt(const Crossing& c, int top) {
    return {c.t, c.leaf, c.u, c.v, c.flip, top, c.normal};
}

// The triangles of a mesh-backed primitive: (mesh, first, count).
void MeshRange(const ShapeSet& shapes, const Prim& prim, const TriangleMesh** mesh, int* first,
               int* count) {
    if (prim.kind == PrimKind::Polygon) {
        *mesh = &shapes.polygonMesh;
        *first = shapes.polygonTriangles[prim.index][0];
        *count = shapes.polygonTriangles[prim.index][1];
    } else {
        *mesh = &shapes.triangleMesh;
        *first = prim.index;
        *count = 1;
    }
}

std::vector<Crossing> UnionOf(const ShapeSet& shapes, const Group& group,
                              const std::vector<int>& nodes, const Ray& ray, double tMin,
                              int source) {
    std::vector<Crossing> all;
    for (size_t i = 0; i < nodes.size(); ++i) {
        std::vector<Crossing> c = GroupCrossings(shapes, group, nodes[i], ray, tMin, source);
        all = i == 0 ? std::move(c) : CombineCsg(CsgOp::Union, all, c);
    }
    return all;
}

// Whether the ray meets box `b` ahead of its start, or starts inside it.
bool MeetsBox(const Bounds3& b, const Ray& ray) {
    const Roots box = BoxRoots({0.5 * (b.lower + b.upper), 0.5 * (b.upper - b.lower)}, ray);
    return box.count == 2 && box.t[1] > 0.0;
}

// The primitive the reference shades hit `c` of a group as (--compat=rtrace): it evaluates the
// tree as the reference does, to learn the path it records for that crossing.
int RtraceShadingPrim(const ShapeSet& shapes, const Group& group, const Ray& ray, double tMin,
                      int source, const Crossing& c) {
    const RtraceCsgShading& rt = *group.rtrace;
    if (rt.nodes[rt.root].IsLeaf()) {
        // The tree is one primitive to the reference: the hit has only its own attributes.
        const auto alias = rt.alias.find({c.leaf, rt.inherits[rt.root]});
        return alias == rt.alias.end() ? c.leaf : alias->second;
    }
    std::vector<std::vector<Crossing>> lists(rt.leafNode.size());
    std::vector<bool> known(rt.leafNode.size(), false);
    const RtraceCrossingsFn crossings = [&](int leaf) -> const std::vector<Crossing>& {
        if (!known[leaf]) {
            lists[leaf] = GroupCrossings(shapes, group, rt.leafNode[leaf], ray, tMin, source);
            known[leaf] = true;
        }
        return lists[leaf];
    };
    const RtraceReachesFn reaches = [&](int node, double min) {
        return MeetsBox(rt.boxes[node], {ray.org + std::max(min, 0.0) * ray.dir, ray.dir});
    };
    const RtraceCsgHit hit = RtraceCsgFirstHit(rt.nodes, rt.root, crossings, reaches);
    if (!hit.found) return c.leaf;
    const Crossing& same = lists[hit.leaf][hit.index];
    if (same.leaf != c.leaf || same.t != c.t) return c.leaf;  // another crossing: no path known
    const int end = RtraceCsgWalkEnd(rt.nodes, rt.root, hit.depth, hit.bits);
    const auto alias = rt.alias.find({c.leaf, rt.inherits[end]});
    return alias == rt.alias.end() ? c.leaf : alias->second;
}

}  // namespace

bool IsMesh(PrimKind kind) {
    return kind == PrimKind::Polygon || kind == PrimKind::Triangle;
}

bool MeshFacesAway(const ShapeSet& shapes, int index, const Vec3& dir) {
    const Prim& prim = shapes.prims[index];
    if (prim.kind == PrimKind::Polygon)
        return glm::dot(dir, shapes.polygonNormals[prim.index]) >= 0.0;
    for (const Vec3& n : shapes.smoothTriangles[prim.index].normal)
        if (glm::dot(dir, n) < 0.0) return false;
    return true;
}

std::vector<Crossing> GroupCrossings(const ShapeSet& shapes, const Group& group, int node,
                                     const Ray& ray, double tMin, int source) {
    const GroupNode& n = group.nodes[node];
    if (n.kind == GroupNode::Kind::Leaf)
        return PrimCrossings(shapes, n.prim, ray, tMin, n.prim == source);
    if (n.kind == GroupNode::Kind::List) {
        // A list is one surface made of its members: all their crossings, nearest first.
        std::vector<Crossing> all;
        for (int member : n.left) {
            const std::vector<Crossing> c =
                GroupCrossings(shapes, group, member, ray, tMin, source);
            all.insert(all.end(), c.begin(), c.end());
        }
        std::sort(all.begin(), all.end(),
                  [](const Crossing& a, const Crossing& b) { return a.t < b.t; });
        return all;
    }
    const std::vector<Crossing> left = UnionOf(shapes, group, n.left, ray, tMin, source);
    return CombineCsg(n.op, left, UnionOf(shapes, group, n.right, ray, tMin, source));
}

Bounds3 PrimBounds(const ShapeSet& shapes, int index) {
    const Prim& prim = shapes.prims[index];
    if (prim.kind == PrimKind::Group) return shapes.groups[prim.index].bounds;
    if (prim.kind == PrimKind::Glyph) return GlyphBounds(shapes.glyphs[prim.index]);
    if (prim.kind == PrimKind::Patch) return PatchBounds(shapes.patches[prim.index]);
    Bounds3 b;
    if (IsMesh(prim.kind)) {
        const TriangleMesh* mesh;
        int first, count;
        MeshRange(shapes, prim, &mesh, &first, &count);
        for (int i = first; i < first + count; ++i)
            for (auto v : mesh->indices[i]) b.Extend(Vec3(mesh->vertices[v]));
        return b;
    }
    const Bounds3 local = prim.kind == PrimKind::Sphere ? SphereBounds(shapes.spheres[prim.index])
                          : prim.kind == PrimKind::Box  ? BoxBounds(shapes.boxes[prim.index])
                                                        : ConeBounds(shapes.cones[prim.index]);
    if (prim.transform < 0) return local;
    const Mat4& m = shapes.transforms[prim.transform].toRender;
    for (int corner = 0; corner < 8; ++corner)
        b.Extend(m.TransformPoint(Vec3(corner & 1 ? local.upper.x : local.lower.x,
                                       corner & 2 ? local.upper.y : local.lower.y,
                                       corner & 4 ? local.upper.z : local.lower.z)));
    return b;
}

std::vector<Crossing> PrimCrossings(const ShapeSet& shapes, int index, const Ray& ray, double tMin,
                                    bool fromSurface) {
    const Prim& prim = shapes.prims[index];
    std::vector<Crossing> out;
    auto add = [&](double t, float u, float v) {
        if (!(t > tMin)) return;
        const Vec3 n = PrimNormal(shapes, index, ray.org + t * ray.dir, u, v);
        out.push_back({t, glm::dot(n, ray.dir) < 0.0, index, false, u, v});
    };
    if (prim.kind == PrimKind::Glyph) {
        const GlyphPrism& g = shapes.glyphs[prim.index];
        // --compat=rtrace: the reference tests its own box first.
        if (g.referenceBox && !MeetsBox(*g.referenceBox, ray)) return out;
        std::vector<GlyphCrossing> glyph;
        GlyphCrossings(g, ray, &glyph);
        for (const GlyphCrossing& c : glyph)
            if (c.t > tMin) out.push_back({c.t, c.entering, index, false, 0.0f, 0.0f, c.normal});
        return out;
    }
    if (prim.kind == PrimKind::Patch) {
        for (const PatchHit& h : IntersectPatchAll(shapes.patches[prim.index], ray, tMin, 1e300))
            out.push_back({h.t, glm::dot(h.normal, ray.dir) < 0.0, index, false,
                           static_cast<float>(h.u), static_cast<float>(h.v), h.normal});
        return out;
    }
    if (IsMesh(prim.kind)) {
        if (fromSurface) return out;  // a flat surface cannot be met again
        const TriangleMesh* mesh;
        int first, count;
        MeshRange(shapes, prim, &mesh, &first, &count);
        for (int i = first; i < first + count; ++i) {
            const auto& idx = mesh->indices[i];
            TriangleHit h;
            if (IntersectTriangle(Vec3(mesh->vertices[idx[0]]), Vec3(mesh->vertices[idx[1]]),
                                  Vec3(mesh->vertices[idx[2]]), ray, &h)) {
                add(h.t, static_cast<float>(h.u), static_cast<float>(h.v));
                break;  // one plane, one crossing (shared triangle edges would repeat it)
            }
        }
        return out;
    }
    const LocalRay local = ToLocal(shapes, prim, ray);
    Roots roots = QuadricRoots(shapes, prim, local.ray);
    int first = 0;
    if (fromSurface && roots.count == 2)
        first = std::abs(roots.t[0]) <= std::abs(roots.t[1]) ? 1 : 0;
    for (int i = 0; i < roots.count; ++i)
        if (!fromSurface || (roots.count == 2 && i == first))
            add(ToRenderDistance(local, ray, roots.t[i]), 0.0f, 0.0f);
    return out;
}

bool PrimBlocks(const ShapeSet& shapes, int index, const Ray& ray, double tMin, double tMax,
                int source) {
    const Prim& prim = shapes.prims[index];
    const bool quadric =
        prim.kind == PrimKind::Sphere || prim.kind == PrimKind::Box || prim.kind == PrimKind::Cone;
    if (quadric && prim.transform < 0) {
        double t;
        return NearestRoot(QuadricRoots(shapes, prim, ray), tMin, tMax, index == source, &t);
    }
    Hit hit;
    return IntersectPrim(shapes, index, ray, tMin, tMax, source, &hit);
}

Vec3 PrimNormal(const ShapeSet& shapes, int index, const Vec3& p, float u, float v) {
    const Prim& prim = shapes.prims[index];
    switch (prim.kind) {
        case PrimKind::Polygon:
            return shapes.polygonNormals[prim.index];
        case PrimKind::Triangle: {
            const SmoothTriangle& tri = shapes.smoothTriangles[prim.index];
            return glm::normalize((1.0 - u - v) * tri.normal[0] + double(u) * tri.normal[1] +
                                  double(v) * tri.normal[2]);
        }
        case PrimKind::Patch:
            return PatchNormal(shapes.patches[prim.index], u, v);
        case PrimKind::Group:
        case PrimKind::Glyph:
            // Groups are never shaded themselves; glyphs hand their normal over with the hit.
            return Vec3(0.0, 0.0, 1.0);
        default:
            break;
    }
    if (prim.transform < 0) return QuadricNormal(shapes, prim, p);
    const Transform& x = shapes.transforms[prim.transform];
    const Vec3 n = QuadricNormal(shapes, prim, x.fromRender.TransformPoint(p));
    return glm::normalize(x.toRender.TransformNormal(n) * x.orientation);
}

bool IntersectPrim(const ShapeSet& shapes, int index, const Ray& ray, double tMin, double tMax,
                   int source, Hit* hit) {
    const Prim& prim = shapes.prims[index];
    if (prim.kind != PrimKind::Group) {
        for (const Crossing& c : PrimCrossings(shapes, index, ray, tMin, index == source))
            if (c.t < tMax) {
                *hit = HitAt(c, index);
                return true;
            }
        return false;
    }
    const Group& group = shapes.groups[prim.index];
    if (source >= 0 && shapes.prims[source].base >= 0) source = shapes.prims[source].base;
    for (const Crossing& c : GroupCrossings(shapes, group, group.root, ray, tMin, source))
        if (c.t < tMax) {
            *hit = HitAt(c, index);
            if (group.rtrace) hit->prim = RtraceShadingPrim(shapes, group, ray, tMin, source, c);
            return true;
        }
    return false;
}

}  // namespace sfft
