#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "geometry/patch_tessellation.h"
#include "geometry/polygon.h"
#include "geometry/shapes.h"
#include "render/render_scene.h"
#include "render/shading.h"
#include "util/roundoff.h"

namespace sfft {

namespace {

[[noreturn]] void NotSupported(const std::string& feature, const FileLoc& loc) {
    throw InputError(loc, "not supported yet: " + feature);
}

Mat4 Translation(const Vec3& t) {
    Mat4 m = Mat4::Identity();
    for (int i = 0; i < 3; ++i) m.m[i][3] = t[i];
    return m;
}

// What an object inherits from the CSG trees and lists around it: their composed
// transformation, and the outermost explicit surface, refraction and textures (sff.md §12).
struct Context {
    std::optional<Mat4> toWorld;
    int group = -1;
    int surface = -1;
    double refraction = -1.0;
    int textures = -1;
    const Object* list = nullptr;  // the list the object is a member of
};

// A node's own surface, refraction and textures (-1, a refraction < 1, none: not given).
struct Shading {
    int surface = -1;
    double refraction = -1.0;
    std::vector<int> textures;
    bool operator<(const Shading& o) const {
        return std::tie(surface, refraction, textures) <
               std::tie(o.surface, o.refraction, o.textures);
    }
};

class Builder {
  public:
    Builder(const Scene& scene, const BuildOptions& options, Warnings* warnings)
        : scene_(scene), options_(options), warnings_(warnings) {}

    RenderScene Build();

  private:
    // Adds an object; inside a group, returns the group nodes it became.
    std::vector<int> AddObject(const Object& object, const Context& parent);
    std::vector<int> AddGroupObject(const Object& object, Context ctx);
    // `perVertexSurfaces`: a triangle of a block whose records carry their own surfaces (the
    // object's surface does not apply).
    int AddPrim(PrimKind kind, int index, const Object& object, const Context& ctx,
                bool perVertexSurfaces = false);
    std::vector<int> AddQuadric(PrimKind kind, const Object& object, const Context& ctx);
    std::vector<int> AddPolygons(const Object& object, const PolygonBlock& block,
                                 const Context& ctx);
    std::vector<int> AddTriangles(const Object& object, const TriangleBlock& block,
                                  const Context& ctx);
    std::vector<int> AddText(const Object& object, const TextShape& text, const Context& ctx);
    std::vector<int> AddPatches(const Object& object, const PatchBlock& block, const Context& ctx);
    int AddSmoothTriangle(const Object& object, const Context& ctx, const std::array<Vec3, 3>& p,
                          const std::array<Vec3, 3>& normal, const std::array<int, 3>& surfaces,
                          bool perVertexSurfaces = false);
    int AddLeaf(const Context& ctx, int prim);
    void AddRtraceCsgShading(int group);
    static bool WithinReferenceDepth(const RtraceCsgShading& rt);
    int EncloseAsReference(const Group& group, int root, RtraceCsgShading* rt) const;
    static std::vector<Shading> InheritedShadings(const std::vector<Shading>& shading,
                                                  RtraceCsgShading* rt);
    void AddShadingAliases(const Group& group, const std::vector<Shading>& inherited,
                           RtraceCsgShading* rt);
    int RtraceNode(const Group& group, int node, RtraceCsgShading* rt,
                   std::vector<Shading>* shading);
    int TextureChain(const std::vector<int>& textures);
    static Vec3 ToWorld(const Context& ctx, const Vec3& p) {
        return ctx.toWorld ? ctx.toWorld->TransformPoint(p) : p;
    }
    std::uint32_t AddVertex(TriangleMesh& mesh, const Vec3& p) {
        mesh.vertices.emplace_back(p);
        return static_cast<std::uint32_t>(mesh.vertices.size() - 1);
    }
    Bounds3 NodeBounds(const Group& group, int node) const;

    const Scene& scene_;
    BuildOptions options_;
    Warnings* warnings_;
    RenderScene out_;
    Vec3 origin_{0.0};
    TextContext text_;  // fonts and layout state carry over from one text object to the next
    // --compat=rtrace: per group node, CSG nodes' own shading; per group primitive, what it has
    // apart from its CSG nodes (its own, or its list's).
    std::vector<std::map<int, Shading>> nodeShading_;
    std::map<int, Shading> primShading_;
};

RenderScene Builder::Build() {
    origin_ = scene_.camera.eye;
    out_.worldOrigin = origin_;
    out_.camera = scene_.camera;
    out_.camera.eye -= origin_;
    out_.camera.look -= origin_;
    out_.background = scene_.background;
    out_.ambient = scene_.ambient;
    out_.surfaces = scene_.surfaces;
    for (Light light : scene_.lights) {
        light.position -= origin_;
        out_.lights.push_back(light);
    }
    // Room for a primitive per object and the quadrics' shapes, so that these vectors do not
    // double as they fill (blocks of polygons or triangles add more primitives).
    size_t spheres = 0, boxes = 0, cones = 0;
    for (const Object& object : scene_.objects) {
        spheres += std::holds_alternative<SphereShape>(object.shape);
        boxes += std::holds_alternative<BoxShape>(object.shape);
        cones += std::holds_alternative<ConeShape>(object.shape);
    }
    out_.prims.reserve(scene_.objects.size());
    out_.spheres.reserve(spheres);
    out_.spherePrim.reserve(spheres);
    out_.boxes.reserve(boxes);
    out_.boxPrim.reserve(boxes);
    out_.cones.reserve(cones);
    out_.conePrim.reserve(cones);
    for (int root : scene_.roots) AddObject(scene_.objects[root], Context{});
    for (Group& g : out_.groups) g.bounds = NodeBounds(g, g.root);
    if (options_.compat.ShadesCsgAsReference())
        for (size_t g = 0; g < out_.groups.size(); ++g) AddRtraceCsgShading(static_cast<int>(g));
    for (TriangleMesh* mesh : {&out_.polygonMesh, &out_.triangleMesh})
        mesh->vertices.reserve(mesh->vertices.size() + 1);
    for (Prim& prim : out_.prims)
        prim.opaque =
            prim.surface >= 0 && !AnyAbove(out_.surfaces[prim.surface].transparent, kRoundoff);
    out_.compat = options_.compat;
    out_.oneSidedMeshes = options_.compat.OneSidedMeshes();
    return std::move(out_);
}

int Builder::AddPrim(PrimKind kind, int index, const Object& object, const Context& ctx,
                     bool perVertexSurfaces) {
    const int objectSurface = perVertexSurfaces ? -1 : object.surface;
    Prim prim{kind, index, ctx.surface >= 0 ? ctx.surface : objectSurface,
              ctx.refraction > 0.0 ? ctx.refraction : object.refraction};
    prim.group = ctx.group;
    prim.textures = ctx.textures;
    if (prim.textures < 0 && !object.textures.empty()) {
        prim.textures = static_cast<int>(out_.textureChains.size());
        out_.textureChains.push_back(object.textures);
    }
    out_.prims.push_back(prim);
    const int added = static_cast<int>(out_.prims.size() - 1);
    if (options_.compat.ShadesCsgAsReference() && ctx.group >= 0) {
        const Object* list = ctx.list;
        Shading own{objectSurface, object.refraction, object.textures};
        if (list && list->surface >= 0) own.surface = list->surface;
        if (list && list->refraction >= 1.0 - kRoundoff) own.refraction = list->refraction;
        if (list && !list->textures.empty()) own.textures = list->textures;
        primShading_[added] = own;
    }
    return added;
}

int Builder::AddLeaf(const Context& ctx, int prim) {
    Group& g = out_.groups[ctx.group];
    GroupNode node;
    node.prim = prim;
    g.nodes.push_back(node);
    return static_cast<int>(g.nodes.size() - 1);
}

std::vector<int> Builder::AddObject(const Object& object, const Context& parent) {
    Context ctx = parent;
    if (object.transform)
        ctx.toWorld = parent.toWorld ? *parent.toWorld * *object.transform : *object.transform;
    switch (object.kind) {
        case ObjectKind::Sphere:
        case ObjectKind::Box:
        case ObjectKind::Cone:
            return AddQuadric(object.kind == ObjectKind::Sphere ? PrimKind::Sphere
                              : object.kind == ObjectKind::Box  ? PrimKind::Box
                                                                : PrimKind::Cone,
                              object, ctx);
        case ObjectKind::Polygon:
            return AddPolygons(object, std::get<PolygonBlock>(object.shape), ctx);
        case ObjectKind::Triangle:
            return AddTriangles(object, std::get<TriangleBlock>(object.shape), ctx);
        case ObjectKind::Patch:
            return AddPatches(object, std::get<PatchBlock>(object.shape), ctx);
        case ObjectKind::Text:
            return AddText(object, std::get<TextShape>(object.shape), ctx);
        case ObjectKind::Csg:
        case ObjectKind::List:
            return AddGroupObject(object, ctx);
    }
    return {};
}

std::vector<int> Builder::AddGroupObject(const Object& object, Context ctx) {
    if (ctx.surface < 0 && object.surface >= 0) ctx.surface = object.surface;
    if (ctx.refraction <= 0.0 && object.refraction >= 1.0 - kRoundoff)
        ctx.refraction = object.refraction;
    if (ctx.textures < 0 && !object.textures.empty()) {
        ctx.textures = static_cast<int>(out_.textureChains.size());
        out_.textureChains.push_back(object.textures);
    }
    const bool top = ctx.group < 0;
    if (top) {
        Group group;
        group.prim = static_cast<int>(out_.prims.size());
        out_.prims.push_back({PrimKind::Group, static_cast<int>(out_.groups.size()), -1, 1.0});
        out_.complexPrims.push_back(group.prim);
        out_.groups.push_back(std::move(group));
        nodeShading_.emplace_back();
        ctx.group = static_cast<int>(out_.groups.size() - 1);
    }
    if (object.kind == ObjectKind::List) ctx.list = &object;
    GroupNode node;
    auto addChildren = [&](const std::vector<int>& children, std::vector<int>* nodes) {
        for (int child : children) {
            const std::vector<int> added = AddObject(scene_.objects[child], ctx);
            nodes->insert(nodes->end(), added.begin(), added.end());
        }
    };
    if (object.kind == ObjectKind::Csg) {
        const auto& csg = std::get<CsgShape>(object.shape);
        node.kind = GroupNode::Kind::Csg;
        node.op = csg.op;
        addChildren(csg.left, &node.left);
        addChildren(csg.right, &node.right);
    } else {
        node.kind = GroupNode::Kind::List;
        addChildren(std::get<ListShape>(object.shape).members, &node.left);
    }
    Group& g = out_.groups[ctx.group];
    g.nodes.push_back(std::move(node));
    const int index = static_cast<int>(g.nodes.size() - 1);
    if (top) g.root = index;
    if (object.kind == ObjectKind::Csg)
        nodeShading_[ctx.group][index] = {
            object.surface, object.refraction >= 1.0 - kRoundoff ? object.refraction : -1.0,
            object.textures};
    return {index};
}

// The reference's binary tree for group node `node`. A CSG node's side with several objects
// is joined by unions as scene.c's csg_convert inserts them: the first two objects are united,
// then each further object is united with the node csg_empty_node finds, the side's top if
// one of its children is not a CSG node, else the first such node down the left children (its
// random choice of side is always left: the generator is not seeded before the scene is read,
// so it returns 0). For sides whose third and later objects are not CSG trees that is a chain,
// the first two innermost. The unions take the surface and refraction of the CSG node they
// are in, and no textures.
int Builder::RtraceNode(const Group& group, int node, RtraceCsgShading* rt,
                        std::vector<Shading>* shading) {
    const GroupNode& n = group.nodes[node];
    auto add = [&](RtraceCsgNode r, const Shading& s) {
        rt->nodes.push_back(r);
        shading->push_back(s);
        return static_cast<int>(rt->nodes.size() - 1);
    };
    if (n.kind != GroupNode::Kind::Csg) {
        RtraceCsgNode leaf;
        leaf.leaf = static_cast<int>(rt->leafNode.size());
        rt->leafNode.push_back(node);
        return add(leaf, Shading{});
    }
    const Shading& own = nodeShading_[&group - out_.groups.data()][node];
    const Shading implicit{own.surface, own.refraction, {}};
    auto side = [&](const std::vector<int>& children) {
        std::vector<int> built;
        for (int child : children) built.push_back(RtraceNode(group, child, rt, shading));
        int top = built[0];
        for (size_t i = 1; i < built.size(); ++i) {
            int found = top, parent = -1;
            if (i > 1)
                while (!rt->nodes[rt->nodes[found].left].IsLeaf() &&
                       !rt->nodes[rt->nodes[found].right].IsLeaf()) {
                    parent = found;
                    found = rt->nodes[found].left;
                }
            RtraceCsgNode u;
            u.left = found;
            u.right = built[i];
            const int added = add(u, implicit);
            if (parent < 0)
                top = added;
            else
                rt->nodes[parent].left = added;
        }
        return top;
    };
    RtraceCsgNode r;
    r.op = n.op;
    r.left = side(n.left);
    r.right = side(n.right);
    return add(r, own);
}

int Builder::TextureChain(const std::vector<int>& textures) {
    if (textures.empty()) return -1;
    for (size_t i = 0; i < out_.textureChains.size(); ++i)
        if (out_.textureChains[i] == textures) return static_cast<int>(i);
    out_.textureChains.push_back(textures);
    return static_cast<int>(out_.textureChains.size() - 1);
}

// --compat=rtrace: rtrace shades a CSG hit with what csg_normal's walk along the hit's
// recorded tree path inherits, and that path can be shorter than the hit's place in the tree
// (geometry/csg_rtrace.h). For every walk that can end elsewhere with another result, each leaf
// gets an alias primitive shaded with that result; hits then carry the alias.
void Builder::AddRtraceCsgShading(int index) {
    Group& group = out_.groups[index];
    if (group.nodes[group.root].kind != GroupNode::Kind::Csg) return;
    auto rt = std::make_shared<RtraceCsgShading>();
    std::vector<Shading> shading;
    rt->root = RtraceNode(group, group.root, rt.get(), &shading);
    if (!WithinReferenceDepth(*rt)) return;
    rt->root = EncloseAsReference(group, rt->root, rt.get());
    if (rt->root < 0) return;  // nothing left (the reference stops: "no OBJECTS")
    const std::vector<Shading> inherited = InheritedShadings(shading, rt.get());
    size_t leaves = 0;
    for (const GroupNode& n : group.nodes) leaves += n.kind == GroupNode::Kind::Leaf;
    if (leaves * inherited.size() > (size_t{1} << 20)) return;  // too many to tell apart
    AddShadingAliases(group, inherited, rt.get());
    if (!rt->alias.empty()) group.rtrace = std::move(rt);
}

// The reference stops on a tree whose path reaches 224 levels ("too big CSG TREE PATH").
bool Builder::WithinReferenceDepth(const RtraceCsgShading& rt) {
    constexpr int kMaxDepth = 224;
    std::vector<std::pair<int, int>> pending{{rt.root, 0}};
    while (!pending.empty()) {
        const auto [node, depth] = pending.back();
        pending.pop_back();
        if (depth >= kMaxDepth) return false;
        if (rt.nodes[node].IsLeaf()) continue;
        pending.push_back({rt.nodes[node].left, depth + 1});
        pending.push_back({rt.nodes[node].right, depth + 1});
    }
    return true;
}

// csg_enclose, children first: a union with an empty side becomes its other side; an
// intersection with an empty side or of disjoint boxes is empty; a difference with an empty
// left side is empty, and one with an empty right side or disjoint boxes its left side. A node
// dropped so takes its surface, refraction and textures with it. Returns the new root (-1:
// empty) and sets every node's box as the reference makes it.
int Builder::EncloseAsReference(const Group& group, int root, RtraceCsgShading* rt) const {
    struct Part {
        int node = -1;  // -1: empty
        Bounds3 box;
    };
    auto disjoint = [](const Bounds3& a, const Bounds3& b) {
        for (int i = 0; i < 3; ++i)
            if (a.upper[i] < b.lower[i] || a.lower[i] > b.upper[i]) return true;
        return false;
    };
    rt->boxes.resize(rt->nodes.size());
    std::function<Part(int)> simplify = [&](int node) -> Part {
        RtraceCsgNode& n = rt->nodes[node];
        if (n.IsLeaf()) {
            const GroupNode& leaf = group.nodes[rt->leafNode[n.leaf]];
            Bounds3& box = rt->boxes[node];
            if (leaf.kind == GroupNode::Kind::Leaf &&
                out_.prims[leaf.prim].kind == PrimKind::Glyph &&
                out_.glyphs[out_.prims[leaf.prim].index].referenceBox)
                box = *out_.glyphs[out_.prims[leaf.prim].index].referenceBox;
            else
                box = NodeBounds(group, rt->leafNode[n.leaf]);
            return {node, box};
        }
        const Part a = simplify(n.left), b = simplify(n.right);
        switch (n.op) {
            case CsgOp::Union:
                if (a.node < 0) return b;
                if (b.node < 0) return a;
                break;
            case CsgOp::Intersection:
                if (a.node < 0 || b.node < 0 || disjoint(a.box, b.box)) return {};
                break;
            case CsgOp::Difference:
                if (a.node < 0) return {};
                if (b.node < 0 || disjoint(a.box, b.box)) return a;
                break;
        }
        n.left = a.node;
        n.right = b.node;
        Part out{node, a.box};
        if (n.op == CsgOp::Union) {
            out.box.Extend(b.box.lower);
            out.box.Extend(b.box.upper);
        } else if (n.op == CsgOp::Intersection) {
            out.box = {glm::max(a.box.lower, b.box.lower), glm::min(a.box.upper, b.box.upper)};
        }
        rt->boxes[node] = out.box;
        return out;
    };
    return simplify(root).node;
}

// What a walk stopping at each CSG node inherits (rt->inherits, an id per node): the first
// given of each, from the root. A tree reduced to one leaf inherits nothing. Returns the
// shadings by id.
std::vector<Shading> Builder::InheritedShadings(const std::vector<Shading>& shading,
                                                RtraceCsgShading* rt) {
    std::map<Shading, int> ids;
    std::vector<Shading> inherited;
    rt->inherits.assign(rt->nodes.size(), -1);
    auto identify = [&](int node, const Shading& s) {
        const auto id = ids.emplace(s, static_cast<int>(ids.size()));
        if (id.second) inherited.push_back(s);
        rt->inherits[node] = id.first->second;
    };
    if (rt->nodes[rt->root].IsLeaf()) {
        identify(rt->root, Shading{});
        return inherited;
    }
    std::vector<std::pair<int, Shading>> stack{{rt->root, shading[rt->root]}};
    while (!stack.empty()) {
        const std::pair<int, Shading> step = std::move(stack.back());
        stack.pop_back();
        identify(step.first, step.second);
        for (int child : {rt->nodes[step.first].left, rt->nodes[step.first].right}) {
            if (rt->nodes[child].IsLeaf()) continue;
            Shading c = step.second;
            const Shading& own = shading[child];
            if (c.surface < 0 && own.surface >= 0) c.surface = own.surface;
            if (c.refraction < 0.0 && own.refraction > 0.0) c.refraction = own.refraction;
            if (c.textures.empty()) c.textures = own.textures;
            stack.push_back({child, std::move(c)});
        }
    }
    return inherited;
}

// For each leaf and inherited shading that differs from the leaf's own, a primitive that is the
// leaf shaded so (rt->alias).
void Builder::AddShadingAliases(const Group& group, const std::vector<Shading>& inherited,
                                RtraceCsgShading* rt) {
    const std::vector<int> none;
    auto chain = [&](int textures) -> const std::vector<int>& {
        return textures >= 0 ? out_.textureChains[textures] : none;
    };
    for (const GroupNode& n : group.nodes) {
        if (n.kind != GroupNode::Kind::Leaf) continue;
        const Shading& own = primShading_[n.prim];
        for (size_t id = 0; id < inherited.size(); ++id) {
            const Shading& s = inherited[id];
            Prim alias = out_.prims[n.prim];
            alias.surface = s.surface >= 0 ? s.surface : own.surface;
            alias.refraction = s.refraction > 0.0 ? s.refraction : own.refraction;
            const std::vector<int>& textures = s.textures.empty() ? own.textures : s.textures;
            const Prim& leaf = out_.prims[n.prim];
            if (alias.surface == leaf.surface && alias.refraction == leaf.refraction &&
                textures == chain(leaf.textures))
                continue;
            alias.textures = TextureChain(textures);
            alias.base = n.prim;
            out_.prims.push_back(alias);
            rt->alias[{n.prim, static_cast<int>(id)}] = static_cast<int>(out_.prims.size() - 1);
        }
    }
}

std::vector<int> Builder::AddQuadric(PrimKind kind, const Object& object, const Context& ctx) {
    int index = 0;
    // With a transformation the shape stays in object space and rays are mapped into it;
    // without, the shape moves into the render frame.
    const Vec3 shift = ctx.toWorld ? Vec3(0.0) : origin_;
    switch (kind) {
        case PrimKind::Sphere: {
            const auto& s = std::get<SphereShape>(object.shape);
            index = static_cast<int>(out_.spheres.size());
            out_.spheres.push_back({s.center - shift, s.radius});
            break;
        }
        case PrimKind::Box: {
            const auto& b = std::get<BoxShape>(object.shape);
            index = static_cast<int>(out_.boxes.size());
            out_.boxes.push_back({b.center - shift, b.halfSize});
            break;
        }
        default: {
            const auto& c = std::get<ConeShape>(object.shape);
            index = static_cast<int>(out_.cones.size());
            out_.cones.push_back(
                MakeCone(c.base - shift, c.baseRadius, c.apex - shift, c.apexRadius));
            break;
        }
    }
    const int prim = AddPrim(kind, index, object, ctx);
    (kind == PrimKind::Sphere ? out_.spherePrim
     : kind == PrimKind::Box  ? out_.boxPrim
                              : out_.conePrim)
        .push_back(prim);
    if (ctx.toWorld) {
        const Mat4 toRender = Translation(-origin_) * *ctx.toWorld;
        const auto inverse = toRender.Inverse();
        if (!inverse)
            throw InputError(object.loc, "TRANSFORMATION Matrix not invertible (singular)");
        const auto& a = toRender.m;
        const double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
        out_.transforms.push_back({toRender, *inverse, det < 0.0 ? -1.0 : 1.0});
        out_.prims[prim].transform = static_cast<int>(out_.transforms.size() - 1);
        if (ctx.group < 0) out_.complexPrims.push_back(prim);
    }
    if (ctx.group >= 0) return {AddLeaf(ctx, prim)};
    return {};
}

std::vector<int> Builder::AddPolygons(const Object& object, const PolygonBlock& block,
                                      const Context& ctx) {
    std::vector<int> leaves;
    std::vector<std::array<int, 3>> triangles;
    int hidden = 0;
    for (size_t i = 0; i < block.polygons.size(); ++i) {
        // The normal from world coordinates, as the reference computes it (its exact ties
        // decide which polygons it cannot see).
        std::vector<Vec3> outline;
        for (int index : block.polygons[i]) outline.push_back(ToWorld(ctx, block.vertices[index]));
        const Vec3 normal = PolygonNormal(outline);
        if (normal == Vec3(0.0)) {
            warnings_->Add(block.polygonLocs[i], "degenerate polygon (no area) skipped");
            continue;
        }
        if (options_.compat.HidesPolygon(normal)) {
            ++hidden;
            continue;
        }
        const Vec3 gaze = scene_.camera.look - scene_.camera.eye;
        if (options_.compat.CullsWhenReading() &&
            glm::dot(gaze, glm::cross(outline[1] - outline[0], outline[2] - outline[0])) >= 0.0)
            continue;
        if (!TriangulatePolygon(outline, normal, &triangles)) {
            warnings_->Add(block.polygonLocs[i],
                           "self-intersecting polygon rendered as a triangle fan");
            triangles.clear();
            for (size_t k = 1; k + 1 < outline.size(); ++k)
                if (!IsDegenerateTriangle(outline[0], outline[k], outline[k + 1]))
                    triangles.push_back({0, static_cast<int>(k), static_cast<int>(k + 1)});
        }
        const int prim =
            AddPrim(PrimKind::Polygon, static_cast<int>(out_.polygonNormals.size()), object, ctx);
        out_.polygonNormals.push_back(normal);
        TriangleMesh& mesh = out_.polygonMesh;
        out_.polygonTriangles.push_back(
            {static_cast<int>(mesh.indices.size()), static_cast<int>(triangles.size())});
        std::vector<std::uint32_t> ids;
        for (const Vec3& p : outline) ids.push_back(AddVertex(mesh, p - origin_));
        for (const auto& t : triangles) {
            mesh.indices.push_back({ids[t[0]], ids[t[1]], ids[t[2]]});
            mesh.prim.push_back(prim);
        }
        if (ctx.group >= 0) leaves.push_back(AddLeaf(ctx, prim));
    }
    if (hidden > 0)
        warnings_->Add(object.loc, std::to_string(hidden) +
                                       " polygon(s) parallel to the z axis at exactly 45 degrees "
                                       "hidden, as rtrace never hits them (--compat=fixed shows "
                                       "them)");
    return leaves;
}

std::vector<int> Builder::AddTriangles(const Object& object, const TriangleBlock& block,
                                       const Context& ctx) {
    std::vector<int> leaves;
    for (const TriangleRecord& t : block.triangles) {
        std::array<Vec3, 3> p;
        for (int i = 0; i < 3; ++i) p[i] = ToWorld(ctx, t.position[i]) - origin_;
        if (IsDegenerateTriangle(p[0], p[1], p[2])) {
            warnings_->Add(t.loc, "degenerate triangle (no area) skipped");
            continue;
        }
        const Vec3 gaze = scene_.camera.look - scene_.camera.eye;
        if (options_.compat.CullsWhenReading() && glm::dot(gaze, t.normal[0]) >= 0.0 &&
            glm::dot(gaze, t.normal[1]) >= 0.0 && glm::dot(gaze, t.normal[2]) >= 0.0)
            continue;
        std::array<Vec3, 3> normal;
        for (int i = 0; i < 3; ++i)
            // Normals follow the inverse transpose (the reference moves them as directions).
            normal[i] = ctx.toWorld ? ctx.toWorld->TransformNormal(t.normal[i]) : t.normal[i];
        const int prim =
            AddSmoothTriangle(object, ctx, p, normal, t.surface, block.perVertexSurfaces);
        if (ctx.group >= 0) leaves.push_back(AddLeaf(ctx, prim));
    }
    return leaves;
}

int Builder::AddSmoothTriangle(const Object& object, const Context& ctx,
                               const std::array<Vec3, 3>& p, const std::array<Vec3, 3>& normal,
                               const std::array<int, 3>& surfaces, bool perVertexSurfaces) {
    const int prim = AddPrim(PrimKind::Triangle, static_cast<int>(out_.smoothTriangles.size()),
                             object, ctx, perVertexSurfaces);
    SmoothTriangle smooth;
    for (int i = 0; i < 3; ++i) smooth.normal[i] = glm::normalize(normal[i]);
    smooth.surface = surfaces;
    out_.smoothTriangles.push_back(smooth);
    TriangleMesh& mesh = out_.triangleMesh;
    mesh.indices.push_back({AddVertex(mesh, p[0]), AddVertex(mesh, p[1]), AddVertex(mesh, p[2])});
    mesh.prim.push_back(prim);
    return prim;
}

std::vector<int> Builder::AddPatches(const Object& object, const PatchBlock& block,
                                     const Context& ctx) {
    // Patches move with their points (an affine map of the 12 points is the map of the
    // surface); the reference transforms their vertices the same way.
    if (ctx.toWorld && !ctx.toWorld->IsAffine())
        NotSupported("a perspective transformation (65) of patches", object.loc);
    std::vector<Patch> patches;
    for (const auto& indices : block.patches) {
        std::array<Vec3, 12> points;
        for (int i = 0; i < 12; ++i) points[i] = ToWorld(ctx, block.vertices[indices[i]]) - origin_;
        patches.push_back(MakePatch(points));
    }
    std::vector<int> leaves;
    if (options_.patchRate > 0 || options_.patchChordError > 0.0) {
        const int rate = options_.patchChordError > 0.0
                             ? AutoRate(patches, options_.patchChordError)
                             : options_.patchRate;
        const PatchMesh mesh = TessellatePatches(patches, rate);
        for (const auto& t : mesh.triangles) {
            const std::array<Vec3, 3> p{mesh.positions[t[0]], mesh.positions[t[1]],
                                        mesh.positions[t[2]]};
            if (IsDegenerateTriangle(p[0], p[1], p[2])) continue;
            const int prim = AddSmoothTriangle(
                object, ctx, p, {mesh.normals[t[0]], mesh.normals[t[1]], mesh.normals[t[2]]}, {});
            if (ctx.group >= 0) leaves.push_back(AddLeaf(ctx, prim));
        }
        return leaves;
    }
    for (const Patch& patch : patches) {
        const int prim =
            AddPrim(PrimKind::Patch, static_cast<int>(out_.patches.size()), object, ctx);
        out_.patches.push_back(patch);
        if (ctx.group >= 0)
            leaves.push_back(AddLeaf(ctx, prim));
        else
            out_.complexPrims.push_back(prim);
    }
    return leaves;
}

std::vector<int> Builder::AddText(const Object& object, const TextShape& text, const Context& ctx) {
    if (ctx.toWorld && !ctx.toWorld->IsAffine())
        NotSupported("a perspective transformation (65) of text", object.loc);
    std::vector<int> leaves;
    for (GlyphPrism glyph : BuildText(text, &text_)) {
        std::optional<Bounds3> box;
        if (options_.compat.CutsGlyphsByReferenceBoxes()) {
            // The reference's box, and for transformed text the box around its moved corners.
            Vec2 lower, upper;
            ReferenceGlyphBox(*glyph.outline, &lower, &upper);
            box = GlyphBoxBounds(glyph, lower, upper);
            if (ctx.toWorld) {
                Bounds3 moved;
                for (int i = 0; i < 8; ++i)
                    moved.Extend(
                        ctx.toWorld->TransformPoint(Vec3((i & 1) ? box->upper.x : box->lower.x,
                                                         (i & 2) ? box->upper.y : box->lower.y,
                                                         (i & 4) ? box->upper.z : box->lower.z)));
                box = moved;
            }
            box->lower -= origin_;
            box->upper -= origin_;
        }
        glyph.referenceBox = box;
        if (ctx.toWorld) {
            const Mat4& m = *ctx.toWorld;
            glm::dmat3 linear;
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c) linear[c][r] = m.m[r][c];
            glyph.origin = m.TransformPoint(glyph.origin);
            glyph.frame = linear * glyph.frame;
            if (glm::determinant(glyph.frame) == 0.0)
                throw InputError(object.loc, "TRANSFORMATION Matrix not invertible (singular)");
            glyph.inverse = glm::inverse(glyph.frame);
        }
        glyph.origin -= origin_;
        const int prim =
            AddPrim(PrimKind::Glyph, static_cast<int>(out_.glyphs.size()), object, ctx);
        out_.glyphs.push_back(std::move(glyph));
        if (ctx.group >= 0)
            leaves.push_back(AddLeaf(ctx, prim));
        else
            out_.complexPrims.push_back(prim);
    }
    return leaves;
}

Bounds3 Builder::NodeBounds(const Group& group, int index) const {
    const GroupNode& node = group.nodes[index];
    if (node.kind == GroupNode::Kind::Leaf) return PrimBounds(out_, node.prim);
    auto unite = [&](const std::vector<int>& nodes) {
        Bounds3 b;
        for (int n : nodes) {
            const Bounds3 c = NodeBounds(group, n);
            b.Extend(c.lower);
            b.Extend(c.upper);
        }
        return b;
    };
    const Bounds3 left = unite(node.left);
    if (node.kind == GroupNode::Kind::List || node.op == CsgOp::Difference) return left;
    const Bounds3 right = unite(node.right);
    if (node.op == CsgOp::Union) {
        Bounds3 b = left;
        b.Extend(right.lower);
        b.Extend(right.upper);
        return b;
    }
    return {glm::max(left.lower, right.lower), glm::min(left.upper, right.upper)};
}

}  // namespace

RenderScene BuildRenderScene(const Scene& scene, const BuildOptions& options, Warnings* warnings) {
    Builder builder(scene, options, warnings);
    return builder.Build();
}

}  // namespace sfft
