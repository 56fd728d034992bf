#include <cmath>
#include <string>

#include "geometry/patch_tessellation.h"
#include "geometry/polygon.h"
#include "render/primitives.h"
#include "render/render_scene.h"

namespace sfft {

namespace {

[[noreturn]] void NotSupported(const std::string& feature, const FileLoc& loc) {
    throw InputError(loc, "not supported yet: " + feature);
}

// The reference's inside test drops the normal's largest axis, and z on ties; a polygon
// parallel to the z axis at exactly 45 degrees to x and y (|nx| = |ny|, nz = 0) then projects
// onto a line.
bool InvisibleToReference(const Vec3& n) {
    const double ax = std::abs(n.x), ay = std::abs(n.y), az = std::abs(n.z);
    const bool dropsX = ax > ay && ax > az, dropsY = ay > ax && ay > az;
    return !dropsX && !dropsY && n.z == 0.0;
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
    int AddPrim(PrimKind kind, int index, const Object& object, const Context& ctx);
    std::vector<int> AddQuadric(PrimKind kind, const Object& object, const Context& ctx);
    std::vector<int> AddPolygons(const Object& object, const PolygonBlock& block,
                                 const Context& ctx);
    std::vector<int> AddTriangles(const Object& object, const TriangleBlock& block,
                                  const Context& ctx);
    std::vector<int> AddText(const Object& object, const TextShape& text, const Context& ctx);
    std::vector<int> AddPatches(const Object& object, const PatchBlock& block, const Context& ctx);
    int AddSmoothTriangle(const Object& object, const Context& ctx, const std::array<Vec3, 3>& p,
                          const std::array<Vec3, 3>& normal, const std::array<int, 3>& surfaces);
    int AddLeaf(const Context& ctx, int prim);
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
    for (int root : scene_.roots) AddObject(scene_.objects[root], Context{});
    for (Group& g : out_.groups) g.bounds = NodeBounds(g, g.root);
    for (const Prim& p : out_.prims) {
        if (p.kind == PrimKind::Group) continue;
        if (p.surface < 0) {
            out_.hasTransparency = true;  // interpolated surfaces: be conservative
            continue;
        }
        const Rgb& kt = out_.surfaces[p.surface].transparent;
        if (kt.r > 1e-12 || kt.g > 1e-12 || kt.b > 1e-12) out_.hasTransparency = true;
    }
    return std::move(out_);
}

int Builder::AddPrim(PrimKind kind, int index, const Object& object, const Context& ctx) {
    Prim prim{kind, index, ctx.surface >= 0 ? ctx.surface : object.surface,
              ctx.refraction > 0.0 ? ctx.refraction : object.refraction};
    prim.group = ctx.group;
    prim.textures = ctx.textures;
    if (prim.textures < 0 && !object.textures.empty()) {
        prim.textures = static_cast<int>(out_.textureChains.size());
        out_.textureChains.push_back(object.textures);
    }
    out_.prims.push_back(prim);
    return static_cast<int>(out_.prims.size() - 1);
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
    if (ctx.refraction <= 0.0 && object.refraction >= 1.0 - 1e-12)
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
        ctx.group = static_cast<int>(out_.groups.size() - 1);
    }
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
    return {index};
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
        if (options_.rtraceCompatible && InvisibleToReference(normal)) {
            ++hidden;
            continue;
        }
        const Vec3 gaze = scene_.camera.look - scene_.camera.eye;
        if (options_.cullBackfacesAtRead &&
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
        if (options_.cullBackfacesAtRead && glm::dot(gaze, t.normal[0]) >= 0.0 &&
            glm::dot(gaze, t.normal[1]) >= 0.0 && glm::dot(gaze, t.normal[2]) >= 0.0)
            continue;
        Object perVertex = object;
        if (block.perVertexSurfaces) perVertex.surface = -1;
        std::array<Vec3, 3> normal;
        for (int i = 0; i < 3; ++i)
            // Normals follow the inverse transpose (the reference moves them as directions).
            normal[i] = ctx.toWorld ? ctx.toWorld->TransformNormal(t.normal[i]) : t.normal[i];
        const int prim = AddSmoothTriangle(perVertex, ctx, p, normal, t.surface);
        if (ctx.group >= 0) leaves.push_back(AddLeaf(ctx, prim));
    }
    return leaves;
}

int Builder::AddSmoothTriangle(const Object& object, const Context& ctx,
                               const std::array<Vec3, 3>& p, const std::array<Vec3, 3>& normal,
                               const std::array<int, 3>& surfaces) {
    const int prim =
        AddPrim(PrimKind::Triangle, static_cast<int>(out_.smoothTriangles.size()), object, ctx);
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
