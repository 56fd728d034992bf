#include "embree/embree_scene.h"

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace sfft {

namespace {

// An intersect context that carries the double-precision query, so user geometry can solve
// with the exact ray and knows which primitive the ray leaves from.
struct QueryContext {
    RTCIntersectContext base;
    const TraceRay* query;
};

template <class Shape>
struct UserGeometryData {
    const std::vector<Shape>* shapes;
    const std::vector<int>* prims;
};

// Moves a float ray origin off the surface it starts on, in units of float ulps, so it cannot
// re-hit that surface (Waechter and Binder, Ray Tracing Gems ch. 6).
glm::vec3 OffsetOrigin(const glm::vec3& p, const glm::vec3& n) {
    constexpr float origin = 1.0f / 32.0f, floatScale = 1.0f / 65536.0f, intScale = 256.0f;
    glm::vec3 out;
    for (int i = 0; i < 3; ++i) {
        const int offset = static_cast<int>(intScale * n[i]);
        int bits;
        std::memcpy(&bits, &p[i], sizeof bits);
        bits += (p[i] < 0.0f) ? -offset : offset;
        float moved;
        std::memcpy(&moved, &bits, sizeof moved);
        out[i] = std::fabs(p[i]) < origin ? p[i] + floatScale * n[i] : moved;
    }
    return out;
}

struct Lane {
    Ray ray;
    double tMin;
    bool fromSurface;
    bool skip;
};

template <class Shape>
Lane ReadLane(const QueryContext* ctx, RTCRayN* rays, unsigned n, unsigned i, int prim) {
    Lane lane;
    if (n == 1 && ctx->query) {
        const TraceRay& q = *ctx->query;
        lane.ray = q.ray;
        lane.tMin = q.tMin;
        lane.fromSurface = q.source == prim;
        lane.skip = lane.fromSurface && q.sourceSkipped;
        return lane;
    }
    lane.ray.org = Vec3(RTCRayN_org_x(rays, n, i), RTCRayN_org_y(rays, n, i), RTCRayN_org_z(rays, n, i));
    lane.ray.dir = glm::normalize(
        Vec3(RTCRayN_dir_x(rays, n, i), RTCRayN_dir_y(rays, n, i), RTCRayN_dir_z(rays, n, i)));
    lane.tMin = RTCRayN_tnear(rays, n, i);
    lane.fromSurface = lane.skip = false;
    return lane;
}

template <class Shape, Bounds3 (*BoundsFn)(const Shape&)>
void UserBounds(const RTCBoundsFunctionArguments* args) {
    const auto* data = static_cast<const UserGeometryData<Shape>*>(args->geometryUserPtr);
    const Bounds3 b = BoundsFn((*data->shapes)[args->primID]);
    // Pad for the rounding to float.
    const double pad = 1e-6 * std::max({glm::length(b.upper - b.lower), std::fabs(b.lower.x),
                                        std::fabs(b.lower.y), std::fabs(b.lower.z),
                                        std::fabs(b.upper.x), std::fabs(b.upper.y),
                                        std::fabs(b.upper.z)});
    args->bounds_o->lower_x = static_cast<float>(b.lower.x - pad);
    args->bounds_o->lower_y = static_cast<float>(b.lower.y - pad);
    args->bounds_o->lower_z = static_cast<float>(b.lower.z - pad);
    args->bounds_o->upper_x = static_cast<float>(b.upper.x + pad);
    args->bounds_o->upper_y = static_cast<float>(b.upper.y + pad);
    args->bounds_o->upper_z = static_cast<float>(b.upper.z + pad);
}

// Where a quadric and a mesh coincide (a box standing on a floor polygon), the reference finds
// the quadric: it tests quadrics at once and flat objects later, keeping only strictly nearer
// hits. Quadric hits therefore win ties within this tolerance: they are accepted up to `tie`
// beyond the current closest hit, and record a closest distance `tie` short of their own (the
// true distance travels in the hit's u field, which user geometry does not otherwise use).
inline double TieTolerance(double t) { return 2e-6 * std::fabs(t); }

template <class Shape, Roots (*RootsFn)(const Shape&, const Ray&)>
void UserIntersect(const RTCIntersectFunctionNArguments* args) {
    const auto* data = static_cast<const UserGeometryData<Shape>*>(args->geometryUserPtr);
    const auto* ctx = reinterpret_cast<const QueryContext*>(args->context);
    const Shape& shape = (*data->shapes)[args->primID];
    const int prim = (*data->prims)[args->primID];
    RTCRayN* rays = RTCRayHitN_RayN(args->rayhit, args->N);
    RTCHitN* hits = RTCRayHitN_HitN(args->rayhit, args->N);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        const Lane lane = ReadLane<Shape>(ctx, rays, args->N, i, prim);
        if (lane.skip) continue;
        double t;
        float& tfar = RTCRayN_tfar(rays, args->N, i);
        const double limit = tfar + TieTolerance(tfar);
        if (!NearestRoot(RootsFn(shape, lane.ray), lane.tMin, limit, lane.fromSurface, &t))
            continue;
        tfar = static_cast<float>(std::max(lane.tMin, t - TieTolerance(t)));
        RTCHitN_Ng_x(hits, args->N, i) = 0.0f;
        RTCHitN_Ng_y(hits, args->N, i) = 0.0f;
        RTCHitN_Ng_z(hits, args->N, i) = 1.0f;
        RTCHitN_u(hits, args->N, i) = static_cast<float>(t);
        RTCHitN_v(hits, args->N, i) = 0.0f;
        RTCHitN_primID(hits, args->N, i) = args->primID;
        RTCHitN_geomID(hits, args->N, i) = args->geomID;
        RTCHitN_instID(hits, args->N, i, 0) = args->context->instID[0];
    }
}

template <class Shape, Roots (*RootsFn)(const Shape&, const Ray&)>
void UserOccluded(const RTCOccludedFunctionNArguments* args) {
    const auto* data = static_cast<const UserGeometryData<Shape>*>(args->geometryUserPtr);
    const auto* ctx = reinterpret_cast<const QueryContext*>(args->context);
    const Shape& shape = (*data->shapes)[args->primID];
    const int prim = (*data->prims)[args->primID];
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        const Lane lane = ReadLane<Shape>(ctx, args->ray, args->N, i, prim);
        if (lane.skip) continue;
        double t;
        float& tfar = RTCRayN_tfar(args->ray, args->N, i);
        if (NearestRoot(RootsFn(shape, lane.ray), lane.tMin, tfar, lane.fromSurface, &t))
            tfar = -std::numeric_limits<float>::infinity();
    }
}

}  // namespace

struct EmbreeScene::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    UserGeometryData<Sphere> spheres;
    UserGeometryData<Box> boxes;
    UserGeometryData<Cone> cones;
    // Per Embree geometry ID: the mesh it is (or null for user geometry, whose prim table is
    // in the user data).
    std::vector<const TriangleMesh*> meshOf;
    std::vector<const std::vector<int>*> userPrimsOf;

    template <class Shape, Bounds3 (*BoundsFn)(const Shape&), Roots (*RootsFn)(const Shape&, const Ray&)>
    void AddUser(UserGeometryData<Shape>* data, const std::vector<Shape>& shapes,
                 const std::vector<int>& prims) {
        if (shapes.empty()) return;
        *data = {&shapes, &prims};
        RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
        rtcSetGeometryUserPrimitiveCount(geom, static_cast<unsigned>(shapes.size()));
        rtcSetGeometryUserData(geom, data);
        rtcSetGeometryBoundsFunction(geom, &UserBounds<Shape, BoundsFn>, nullptr);
        rtcSetGeometryIntersectFunction(geom, &UserIntersect<Shape, RootsFn>);
        rtcSetGeometryOccludedFunction(geom, &UserOccluded<Shape, RootsFn>);
        rtcCommitGeometry(geom);
        const unsigned id = rtcAttachGeometry(scene, geom);
        rtcReleaseGeometry(geom);
        Register(id, nullptr, &prims);
    }

    void AddMesh(const TriangleMesh& mesh) {
        if (mesh.indices.empty()) return;
        RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
        // One spare element: Embree reads vertices with 16-byte loads.
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
            geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
            mesh.vertices.size() + 1));
        std::memcpy(v, mesh.vertices.data(), mesh.vertices.size() * 3 * sizeof(float));
        auto* idx = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
            geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t),
            mesh.indices.size()));
        std::memcpy(idx, mesh.indices.data(), mesh.indices.size() * 3 * sizeof(std::uint32_t));
        rtcCommitGeometry(geom);
        const unsigned id = rtcAttachGeometry(scene, geom);
        rtcReleaseGeometry(geom);
        Register(id, &mesh, nullptr);
    }

    void Register(unsigned id, const TriangleMesh* mesh, const std::vector<int>* prims) {
        if (meshOf.size() <= id) {
            meshOf.resize(id + 1, nullptr);
            userPrimsOf.resize(id + 1, nullptr);
        }
        meshOf[id] = mesh;
        userPrimsOf[id] = prims;
    }

    int PrimOf(unsigned geomID, unsigned primID) const {
        if (meshOf[geomID]) return meshOf[geomID]->prim[primID];
        return (*userPrimsOf[geomID])[primID];
    }
};

static void ErrorCallback(void*, RTCError code, const char* message) {
    throw std::runtime_error("Embree error " + std::to_string(static_cast<int>(code)) + ": " +
                             (message ? message : ""));
}

EmbreeScene::EmbreeScene(const RenderScene& rs) : impl_(std::make_unique<Impl>()) {
    impl_->device = rtcNewDevice(nullptr);
    if (!impl_->device) throw std::runtime_error("cannot create the Embree device");
    rtcSetDeviceErrorFunction(impl_->device, &ErrorCallback, nullptr);
    impl_->scene = rtcNewScene(impl_->device);
    rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
    impl_->AddUser<Sphere, SphereBounds, SphereRoots>(&impl_->spheres, rs.spheres, rs.spherePrim);
    impl_->AddUser<Box, BoxBounds, BoxRoots>(&impl_->boxes, rs.boxes, rs.boxPrim);
    impl_->AddUser<Cone, ConeBounds, ConeRoots>(&impl_->cones, rs.cones, rs.conePrim);
    impl_->AddMesh(rs.polygonMesh);
    impl_->AddMesh(rs.triangleMesh);
    rtcCommitScene(impl_->scene);
}

EmbreeScene::~EmbreeScene() {
    if (impl_->scene) rtcReleaseScene(impl_->scene);
    if (impl_->device) rtcReleaseDevice(impl_->device);
}

void EmbreeScene::PrepareThread() {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

static void FillRay(const TraceRay& q, RTCRay* r) {
    glm::vec3 org(q.ray.org);
    if (q.offsetNormal != Vec3(0.0)) org = OffsetOrigin(org, glm::vec3(q.offsetNormal));
    r->org_x = org.x;
    r->org_y = org.y;
    r->org_z = org.z;
    r->dir_x = static_cast<float>(q.ray.dir.x);
    r->dir_y = static_cast<float>(q.ray.dir.y);
    r->dir_z = static_cast<float>(q.ray.dir.z);
    r->tnear = static_cast<float>(q.tMin);
    r->tfar = q.tMax >= 3e38 ? std::numeric_limits<float>::infinity() : static_cast<float>(q.tMax);
    r->time = 0.0f;
    r->mask = 0xFFFFFFFFu;
    r->id = 0;
    r->flags = 0;
}

bool EmbreeScene::Intersect(const TraceRay& q, Hit* hit) const {
    QueryContext ctx;
    rtcInitIntersectContext(&ctx.base);
    ctx.query = &q;
    RTCRayHit rh;
    FillRay(q, &rh.ray);
    // A ray leaving a flat primitive must not find it again; the origin offset makes that
    // rare, and this loop makes it impossible.
    for (int attempt = 0; attempt < 4; ++attempt) {
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(impl_->scene, &ctx.base, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
        const TriangleMesh* mesh = impl_->meshOf[rh.hit.geomID];
        hit->prim = impl_->PrimOf(rh.hit.geomID, rh.hit.primID);
        hit->u = rh.hit.u;
        hit->v = rh.hit.v;
        if (!mesh) {
            hit->t = rh.hit.u;  // the exact distance (see UserIntersect)
            return true;
        }
        if (hit->prim == q.source && q.sourceSkipped) {
            rh.ray.tnear = std::nextafter(rh.ray.tfar, std::numeric_limits<float>::infinity());
            rh.ray.tfar = q.tMax >= 3e38 ? std::numeric_limits<float>::infinity()
                                         : static_cast<float>(q.tMax);
            continue;
        }
        // Embree measured from the float (and possibly offset) origin; re-solve the plane of
        // the triangle from the exact origin.
        const auto& idx = mesh->indices[rh.hit.primID];
        const Vec3 v0(mesh->vertices[idx[0]]), v1(mesh->vertices[idx[1]]), v2(mesh->vertices[idx[2]]);
        const Vec3 n = glm::cross(v1 - v0, v2 - v0);
        const double denom = glm::dot(q.ray.dir, n);
        hit->t = denom != 0.0 ? glm::dot(v0 - q.ray.org, n) / denom : rh.ray.tfar;
        return true;
    }
    return false;
}

bool EmbreeScene::Occluded(const TraceRay& q) const {
    QueryContext ctx;
    rtcInitIntersectContext(&ctx.base);
    ctx.query = &q;
    RTCRay ray;
    FillRay(q, &ray);
    rtcOccluded1(impl_->scene, &ctx.base, &ray);
    return ray.tfar < 0.0f;
}

}  // namespace sfft
