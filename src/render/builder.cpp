#include <cmath>
#include <string>

#include "geometry/polygon.h"
#include "render/render_scene.h"

namespace sfft {

namespace {

[[noreturn]] void NotSupported(const std::string& feature, const FileLoc& loc) {
    throw InputError(loc, "not supported yet: " + feature);
}

class Builder {
public:
    Builder(const Scene& scene, const BuildOptions& options, Warnings* warnings)
        : scene_(scene), options_(options), warnings_(warnings) {}

    RenderScene Build();

private:
    void AddObject(const Object& object);
    int AddPrim(PrimKind kind, int index, int surface, double refraction);
    void AddPolygons(const Object& object, const PolygonBlock& block);
    void AddTriangles(const Object& object, const TriangleBlock& block);
    std::uint32_t AddVertex(TriangleMesh& mesh, const Vec3& p) {
        mesh.vertices.emplace_back(p - origin_);
        return static_cast<std::uint32_t>(mesh.vertices.size() - 1);
    }

    const Scene& scene_;
    BuildOptions options_;
    Warnings* warnings_;
    RenderScene out_;
    Vec3 origin_{0.0};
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
    for (const Texture& t : scene_.textures)
        NotSupported(std::string("texture ") + TextureTypeName(t.type) + " (type " +
                         std::to_string(static_cast<int>(t.type)) + ")",
                     t.loc);
    for (int root : scene_.roots) AddObject(scene_.objects[root]);
    for (const Prim& p : out_.prims) {
        if (p.surface < 0) {
            out_.hasTransparency = true;  // interpolated surfaces: be conservative
            continue;
        }
        const Rgb& kt = out_.surfaces[p.surface].transparent;
        if (kt.r > 1e-12 || kt.g > 1e-12 || kt.b > 1e-12) out_.hasTransparency = true;
    }
    return std::move(out_);
}

int Builder::AddPrim(PrimKind kind, int index, int surface, double refraction) {
    out_.prims.push_back({kind, index, surface, refraction});
    return static_cast<int>(out_.prims.size() - 1);
}

void Builder::AddObject(const Object& object) {
    if (object.transform) NotSupported("transformation (65)", object.transformLocs.front());
    switch (object.kind) {
        case ObjectKind::Sphere: {
            const auto& s = std::get<SphereShape>(object.shape);
            out_.spherePrim.push_back(AddPrim(PrimKind::Sphere, static_cast<int>(out_.spheres.size()),
                                              object.surface, object.refraction));
            out_.spheres.push_back({s.center - origin_, s.radius});
            break;
        }
        case ObjectKind::Box: {
            const auto& b = std::get<BoxShape>(object.shape);
            out_.boxPrim.push_back(AddPrim(PrimKind::Box, static_cast<int>(out_.boxes.size()),
                                           object.surface, object.refraction));
            out_.boxes.push_back({b.center - origin_, b.halfSize});
            break;
        }
        case ObjectKind::Cone: {
            const auto& c = std::get<ConeShape>(object.shape);
            out_.conePrim.push_back(AddPrim(PrimKind::Cone, static_cast<int>(out_.cones.size()),
                                            object.surface, object.refraction));
            out_.cones.push_back(
                MakeCone(c.base - origin_, c.baseRadius, c.apex - origin_, c.apexRadius));
            break;
        }
        case ObjectKind::Polygon:
            AddPolygons(object, std::get<PolygonBlock>(object.shape));
            break;
        case ObjectKind::Triangle:
            AddTriangles(object, std::get<TriangleBlock>(object.shape));
            break;
        case ObjectKind::Patch:
            NotSupported("bicubic patch (3)", object.loc);
        case ObjectKind::Text:
            NotSupported("text3d (7)", object.loc);
        case ObjectKind::Csg:
            NotSupported("CSG (66)", object.loc);
        case ObjectKind::List:
            NotSupported("list (67)", object.loc);
    }
}

// The reference's inside test drops the normal's largest axis, and z on ties; a polygon
// parallel to the z axis at exactly 45 degrees to x and y (|nx| = |ny|, nz = 0) then projects
// onto a line.
bool InvisibleToReference(const Vec3& n) {
    const double ax = std::abs(n.x), ay = std::abs(n.y), az = std::abs(n.z);
    const bool dropsX = ax > ay && ax > az, dropsY = ay > ax && ay > az;
    return !dropsX && !dropsY && n.z == 0.0;
}

void Builder::AddPolygons(const Object& object, const PolygonBlock& block) {
    std::vector<std::array<int, 3>> triangles;
    int hidden = 0;
    for (size_t i = 0; i < block.polygons.size(); ++i) {
        std::vector<Vec3> outline;
        for (int index : block.polygons[i]) outline.push_back(block.vertices[index]);
        const Vec3 normal = PolygonNormal(outline);
        if (normal == Vec3(0.0)) {
            warnings_->Add(block.polygonLocs[i], "degenerate polygon (no area) skipped");
            continue;
        }
        if (options_.rtraceCompatible && InvisibleToReference(normal)) {
            ++hidden;
            continue;
        }
        if (!TriangulatePolygon(outline, normal, &triangles)) {
            warnings_->Add(block.polygonLocs[i],
                           "self-intersecting polygon rendered as a triangle fan");
            triangles.clear();
            for (size_t k = 1; k + 1 < outline.size(); ++k)
                if (!IsDegenerateTriangle(outline[0], outline[k], outline[k + 1]))
                    triangles.push_back({0, static_cast<int>(k), static_cast<int>(k + 1)});
        }
        const int prim = AddPrim(PrimKind::Polygon, static_cast<int>(out_.polygonNormals.size()),
                                 object.surface, object.refraction);
        out_.polygonNormals.push_back(normal);
        TriangleMesh& mesh = out_.polygonMesh;
        out_.polygonTriangles.push_back(
            {static_cast<int>(mesh.indices.size()), static_cast<int>(triangles.size())});
        std::vector<std::uint32_t> ids;
        for (const Vec3& p : outline) ids.push_back(AddVertex(mesh, p));
        for (const auto& t : triangles) {
            mesh.indices.push_back({ids[t[0]], ids[t[1]], ids[t[2]]});
            mesh.prim.push_back(prim);
        }
    }
    if (hidden > 0)
        warnings_->Add(object.loc, std::to_string(hidden) +
                                       " polygon(s) parallel to the z axis at exactly 45 degrees "
                                       "hidden, as rtrace never hits them (--compat=fixed shows "
                                       "them)");
}

void Builder::AddTriangles(const Object& object, const TriangleBlock& block) {
    for (const TriangleRecord& t : block.triangles) {
        if (IsDegenerateTriangle(t.position[0], t.position[1], t.position[2])) {
            warnings_->Add(t.loc, "degenerate triangle (no area) skipped");
            continue;
        }
        const int prim = AddPrim(PrimKind::Triangle, static_cast<int>(out_.smoothTriangles.size()),
                                 block.perVertexSurfaces ? -1 : object.surface, object.refraction);
        SmoothTriangle smooth;
        for (int i = 0; i < 3; ++i) smooth.normal[i] = glm::normalize(t.normal[i]);
        smooth.surface = t.surface;
        out_.smoothTriangles.push_back(smooth);
        TriangleMesh& mesh = out_.triangleMesh;
        mesh.indices.push_back({AddVertex(mesh, t.position[0]), AddVertex(mesh, t.position[1]),
                                AddVertex(mesh, t.position[2])});
        mesh.prim.push_back(prim);
    }
}

}  // namespace

RenderScene BuildRenderScene(const Scene& scene, const BuildOptions& options, Warnings* warnings) {
    Builder builder(scene, options, warnings);
    return builder.Build();
}

}  // namespace sfft
