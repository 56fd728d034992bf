#include "embree/embree_scene.h"

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>

#include "util/thread_sanitizer.h"

namespace sfft {

namespace {

// The bounds callbacks run on TBB's workers during rtcCommitScene, where ThreadSanitizer sees
// no handoff. They only read the scene, which nothing writes during the build, so TSan does not
// check them (tsan::IgnoredAccesses): marking the handoff at each callback instead cost one
// release per primitive, which runs out TSan's epochs and hides real races.

// An intersect context that carries the double-precision queries (indexed by the Embree ray's
// id), so user geometry solves with the exact ray and knows which primitive it leaves from.
struct QueryContext {
    RTCIntersectContext base;
    const TraceRay* queries;
    // By ray id: the last (so the nearest) user-geometry hit, whole (its distance in double,
    // the normal a complex primitive computes with the hit); Embree's own hit fields say only
    // which geometry and primitive it was.
    Hit* userHits;
    int* occluders;  // by ray id: where occlusion queries record the user-geometry occluder
};

// What Embree found for one ray, from a single ray's or a packet's lane (the rest only where
// it found something: Embree leaves it unwritten otherwise).
struct EmbreeHit {
    unsigned geomID, primID;
    float u, v, tfar;
};
EmbreeHit HitOf(const RTCRayHit& rh) {
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return {RTC_INVALID_GEOMETRY_ID, 0, 0, 0, 0};
    return {rh.hit.geomID, rh.hit.primID, rh.hit.u, rh.hit.v, rh.ray.tfar};
}
EmbreeHit HitOf(const RTCRayHit16& p, int lane) {
    if (p.hit.geomID[lane] == RTC_INVALID_GEOMETRY_ID) return {RTC_INVALID_GEOMETRY_ID, 0, 0, 0, 0};
    return {p.hit.geomID[lane], p.hit.primID[lane], p.hit.u[lane], p.hit.v[lane], p.ray.tfar[lane]};
}

// The user-geometry hits of a query's rays, as userHits. Resolve reads a ray's slot only for a
// user-geometry hit, which RecordUserHit wrote in the same query, so the slots start
// uninitialised: zeroing a stream's 64 on every query cost more than the rest of the query's
// own work where rays meet little (docs/performance.md, session 14).
template <int N>
union UserHits {
    UserHits() {}
    Hit hits[N];
};

// The exact query behind lane i of a callback.
const TraceRay& QueryOf(const QueryContext* ctx, RTCRayN* rays, unsigned n, unsigned i) {
    return ctx->queries[RTCRayN_id(rays, n, i)];
}

// A user geometry over some of the shapes of one kind. Its members (`shapeIndex`, `prims`)
// are Embree's primitives one each, or, where boxes pile up (see ClusterSize), in clusters of
// spatial neighbours: primitive k then holds members [first[k], first[k + 1]).
//
// What a cluster can rule out for a ray before its members are tested one by one: nothing in
// general, and for spheres those wholly outside the ray's interval, tested side by side.
template <class Shape>
struct ClusterFilter {
    void Add(const Shape&, bool) {}
    unsigned Candidates(unsigned, const Ray&, double, double) const { return ~0u; }
};
template <>
struct ClusterFilter<Sphere> {
    std::vector<SphereBlock> blocks;
    void Add(const Sphere& s, bool startsCluster) {
        if (startsCluster) blocks.emplace_back();
        AddToBlock(s, &blocks.back());
    }
    unsigned Candidates(unsigned cluster, const Ray& ray, double tMin, double tMax) const {
        return SphereBlockCandidates(blocks[cluster], ray, tMin, tMax);
    }
};

// The valid lanes of a packet (bit i for lane i) that a lone shape's exact test must see.
// Packets reach a leaf with all their rays (16 on AVX-512), most of which pass a small sphere
// or a thin cylinder by far: those are ruled out first, four at a time in float on Embree's own
// copy of the rays, and only the rest get the exact test in double, which alone decides a hit.
unsigned ValidLanes(unsigned n, const int* valid) {
    unsigned lanes = 0;
    for (unsigned i = 0; i < n; ++i) lanes |= static_cast<unsigned>(valid[i] == -1) << i;
    return lanes;
}
template <class Shape>
struct PacketFilter {
    void Add(const Shape&) {}
    unsigned Candidates(unsigned, RTCRayN*, unsigned n, const int* valid) const {
        return ValidLanes(n, valid);
    }
};

// Four lanes of Embree's float copy of a packet's rays, and the largest magnitude of each
// origin's coordinates.
struct FloatLanes {
    __m128 ox, oy, oz, dx, dy, dz, originExtent;
};

// The lanes of a packet of 4, 8 or 16 rays that `mayMeet(lanes)` (a mask of four) does not rule
// out, among the valid ones.
template <class MayMeet>
unsigned FloatCandidates(RTCRayN* rays, unsigned n, const int* valid, MayMeet mayMeet) {
    const __m128 absMask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    unsigned lanes = 0;
    for (unsigned i = 0; i < n; i += 4) {
        const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(valid + i));
        const int active =
            _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(v, _mm_set1_epi32(-1))));
        if (active == 0) continue;
        FloatLanes l;
        l.ox = _mm_loadu_ps(&RTCRayN_org_x(rays, n, i));
        l.oy = _mm_loadu_ps(&RTCRayN_org_y(rays, n, i));
        l.oz = _mm_loadu_ps(&RTCRayN_org_z(rays, n, i));
        l.dx = _mm_loadu_ps(&RTCRayN_dir_x(rays, n, i));
        l.dy = _mm_loadu_ps(&RTCRayN_dir_y(rays, n, i));
        l.dz = _mm_loadu_ps(&RTCRayN_dir_z(rays, n, i));
        l.originExtent =
            _mm_max_ps(_mm_and_ps(l.ox, absMask),
                       _mm_max_ps(_mm_and_ps(l.oy, absMask), _mm_and_ps(l.oz, absMask)));
        lanes |= static_cast<unsigned>(active & _mm_movemask_ps(mayMeet(l))) << i;
    }
    return lanes;
}

__m128 Dot(__m128 ax, __m128 ay, __m128 az, __m128 bx, __m128 by, __m128 bz) {
    return _mm_add_ps(_mm_add_ps(_mm_mul_ps(ax, bx), _mm_mul_ps(ay, by)), _mm_mul_ps(az, bz));
}

// How far the float tests below let a line pass a shape before ruling it out: the float ray is
// the exact one rounded (2^-24 relative per coordinate) and, leaving a mesh, its origin moved by
// up to 256 float ulps (OffsetOrigin), so its line lies within 5.3e-5 |o| + 2e-7 (|o| + |c|) of
// the exact line near a shape at c, and the float arithmetic adds about 1e-6 (|o| + |c|). The
// margin, kFloatMargin (|o| + |c| + the shape's size) in the coordinates' largest magnitudes, is
// several times that (Aggregate.PacketsKeepGrazingRays loses grazing rays with a hundredth of
// it).
constexpr float kFloatMargin = 4e-4f;

// A lane may meet a sphere unless its float line passes the centre farther than r + margin.
template <>
struct PacketFilter<Sphere> {
    struct FloatSphere {
        float x, y, z;
        float reach;  // r + the margin for the sphere's own size and place
    };
    std::vector<FloatSphere> spheres;  // by primitive; empty when clustered

    void Add(const Sphere& s) {
        const double extent =
            std::max({std::fabs(s.center.x), std::fabs(s.center.y), std::fabs(s.center.z)}) +
            s.radius;
        spheres.push_back({static_cast<float>(s.center.x), static_cast<float>(s.center.y),
                           static_cast<float>(s.center.z),
                           static_cast<float>(s.radius + kFloatMargin * extent)});
    }

    unsigned Candidates(unsigned primID, RTCRayN* rays, unsigned n, const int* valid) const {
        if (n % 4 != 0 || spheres.empty()) return ValidLanes(n, valid);
        const FloatSphere& s = spheres[primID];
        return FloatCandidates(rays, n, valid, [&s](const FloatLanes& l) {
            const __m128 fx = _mm_sub_ps(l.ox, _mm_set1_ps(s.x));
            const __m128 fy = _mm_sub_ps(l.oy, _mm_set1_ps(s.y));
            const __m128 fz = _mm_sub_ps(l.oz, _mm_set1_ps(s.z));
            const __m128 b = _mm_div_ps(Dot(fx, fy, fz, l.dx, l.dy, l.dz),
                                        Dot(l.dx, l.dy, l.dz, l.dx, l.dy, l.dz));
            const __m128 gx = _mm_sub_ps(fx, _mm_mul_ps(b, l.dx));
            const __m128 gy = _mm_sub_ps(fy, _mm_mul_ps(b, l.dy));
            const __m128 gz = _mm_sub_ps(fz, _mm_mul_ps(b, l.dz));
            const __m128 reach = _mm_add_ps(_mm_set1_ps(s.reach),
                                            _mm_mul_ps(_mm_set1_ps(kFloatMargin), l.originExtent));
            // Kept where the comparison is false, a NaN included.
            return _mm_cmpnlt_ps(_mm_mul_ps(reach, reach), Dot(gx, gy, gz, gx, gy, gz));
        });
    }
};

// A lane may meet a cone unless its float line passes the axis farther than the wider rim +
// margin, as ConeNearestRoot's first test in double. Lines within 0.01 of the axis's direction
// are kept: there the float cross product d x w, of length sin(angle), loses too much.
template <>
struct PacketFilter<Cone> {
    struct FloatCone {
        float x, y, z, wx, wy, wz;
        float reach;  // the wider rim + the margin for the cone's own size and place
    };
    std::vector<FloatCone> cones;  // by primitive; empty when clustered

    void Add(const Cone& c) {
        const double rim = std::max(c.baseRadius, c.baseRadius + c.slope * c.height);
        const double extent =
            std::max({std::fabs(c.base.x), std::fabs(c.base.y), std::fabs(c.base.z)}) + c.height +
            rim;
        cones.push_back({static_cast<float>(c.base.x), static_cast<float>(c.base.y),
                         static_cast<float>(c.base.z), static_cast<float>(c.w.x),
                         static_cast<float>(c.w.y), static_cast<float>(c.w.z),
                         static_cast<float>(rim + kFloatMargin * extent)});
    }

    unsigned Candidates(unsigned primID, RTCRayN* rays, unsigned n, const int* valid) const {
        if (n % 4 != 0 || cones.empty()) return ValidLanes(n, valid);
        const FloatCone& c = cones[primID];
        return FloatCandidates(rays, n, valid, [&c](const FloatLanes& l) {
            const __m128 wx = _mm_set1_ps(c.wx), wy = _mm_set1_ps(c.wy), wz = _mm_set1_ps(c.wz);
            const __m128 fx = _mm_sub_ps(l.ox, _mm_set1_ps(c.x));
            const __m128 fy = _mm_sub_ps(l.oy, _mm_set1_ps(c.y));
            const __m128 fz = _mm_sub_ps(l.oz, _mm_set1_ps(c.z));
            const __m128 nx = _mm_sub_ps(_mm_mul_ps(l.dy, wz), _mm_mul_ps(wy, l.dz));
            const __m128 ny = _mm_sub_ps(_mm_mul_ps(l.dz, wx), _mm_mul_ps(wz, l.dx));
            const __m128 nz = _mm_sub_ps(_mm_mul_ps(l.dx, wy), _mm_mul_ps(wx, l.dy));
            const __m128 across = Dot(fx, fy, fz, nx, ny, nz), nn = Dot(nx, ny, nz, nx, ny, nz);
            const __m128 reach = _mm_add_ps(_mm_set1_ps(c.reach),
                                            _mm_mul_ps(_mm_set1_ps(kFloatMargin), l.originExtent));
            const __m128 far = _mm_and_ps(
                _mm_cmpgt_ps(nn, _mm_set1_ps(1e-4f)),
                _mm_cmpgt_ps(_mm_mul_ps(across, across), _mm_mul_ps(_mm_mul_ps(reach, reach), nn)));
            return _mm_andnot_ps(far, _mm_castsi128_ps(_mm_set1_epi32(-1)));
        });
    }
};

template <class Shape>
struct UserGeometryData {
    const std::vector<Shape>* shapes = nullptr;
    std::vector<int> shapeIndex;
    std::vector<int> prims;
    std::vector<unsigned> first;  // empty: one member per primitive
    ClusterFilter<Shape> filter;
    PacketFilter<Shape> packetFilter;  // for primitives of one member

    unsigned Begin(unsigned primID) const { return first.empty() ? primID : first[primID]; }
    unsigned End(unsigned primID) const { return first.empty() ? primID + 1 : first[primID + 1]; }
    unsigned Primitives() const {
        return static_cast<unsigned>(first.empty() ? prims.size() : first.size() - 1);
    }
};

// Transformed quadrics and groups: one user primitive each.
struct ComplexGeometryData {
    const ShapeSet* scene = nullptr;
    std::vector<int> prims;
};

// A mesh of the primitives Embree sees (those outside groups); Embree's primID indexes
// `triangle`, the triangle's index in the ShapeSet mesh.
struct MeshData {
    const ShapeSet* scene = nullptr;
    const TriangleMesh* mesh = nullptr;
    std::vector<std::uint32_t> triangle;
};

void CullBackfaces(const RTCFilterFunctionNArguments* args) {
    const auto* data = static_cast<const MeshData*>(args->geometryUserPtr);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        const unsigned primID = RTCHitN_primID(args->hit, args->N, i);
        const int prim = data->mesh->prim[data->triangle[primID]];
        const Vec3 dir(RTCRayN_dir_x(args->ray, args->N, i), RTCRayN_dir_y(args->ray, args->N, i),
                       RTCRayN_dir_z(args->ray, args->N, i));
        if (MeshFacesAway(*data->scene, prim, dir)) args->valid[i] = 0;
    }
}

// Moves a float ray origin off the surface it starts on, in units of float ulps, so it cannot
// re-hit that surface (Waechter and Binder, Ray Tracing Gems ch. 6). Their fixed offset for
// coordinates near zero (below 1/32, moved by 1/65536) is taken relative to the point's largest
// coordinate instead: in the eye-centred render frame a whole scene may lie within 1/32 of the
// eye (a scene of millimetre size), where a fixed 1/65536 opens gaps in contact shadows.
// Lanes x, y, z of p and n at once (lane 3 is zero), each as the scalar steps would.
__m128 OffsetOrigin(__m128 p, __m128 n) {
    const __m128 abs = _mm_and_ps(p, _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff)));
    __m128 magnitude = _mm_max_ps(abs, _mm_shuffle_ps(abs, abs, _MM_SHUFFLE(2, 3, 0, 1)));
    magnitude =
        _mm_max_ps(magnitude, _mm_shuffle_ps(magnitude, magnitude, _MM_SHUFFLE(1, 0, 3, 2)));
    const __m128 origin = _mm_div_ps(magnitude, _mm_set1_ps(32.0f));
    const __m128 floatScale = _mm_div_ps(magnitude, _mm_set1_ps(65536.0f));
    const __m128i offset = _mm_cvttps_epi32(_mm_mul_ps(_mm_set1_ps(256.0f), n));
    const __m128i negative = _mm_castps_si128(_mm_cmplt_ps(p, _mm_setzero_ps()));
    const __m128i step = _mm_sub_epi32(_mm_xor_si128(offset, negative), negative);
    const __m128 moved = _mm_castsi128_ps(_mm_add_epi32(_mm_castps_si128(p), step));
    // At the eye itself (every coordinate 0) both scales are 0 and p stays where it is: the
    // integer step would turn 0 into a NaN for a negative direction.
    const __m128 nearZero = _mm_cmple_ps(abs, origin);
    const __m128 nudged = _mm_add_ps(p, _mm_mul_ps(floatScale, n));
    return _mm_or_ps(_mm_and_ps(nearZero, nudged), _mm_andnot_ps(nearZero, moved));
}

// Three doubles as floats in lanes 0-2, lane 3 zero.
__m128 ToFloats(const Vec3& v) {
    return _mm_movelh_ps(_mm_cvtpd_ps(_mm_loadu_pd(&v.x)), _mm_cvtpd_ps(_mm_load_sd(&v.z)));
}

void SetBounds(const Bounds3& b, RTCBounds* out) {
    // Pad for the rounding to float.
    const double pad =
        1e-6 * std::max({glm::length(b.upper - b.lower), std::fabs(b.lower.x), std::fabs(b.lower.y),
                         std::fabs(b.lower.z), std::fabs(b.upper.x), std::fabs(b.upper.y),
                         std::fabs(b.upper.z)});
    out->lower_x = static_cast<float>(b.lower.x - pad);
    out->lower_y = static_cast<float>(b.lower.y - pad);
    out->lower_z = static_cast<float>(b.lower.z - pad);
    out->upper_x = static_cast<float>(b.upper.x + pad);
    out->upper_y = static_cast<float>(b.upper.y + pad);
    out->upper_z = static_cast<float>(b.upper.z + pad);
}

// A user-geometry hit: Embree keeps it as the nearest so far at TieTolerance short of its
// distance (geometry/aggregate.h), and the hit itself goes to the query context's userHits.
void RecordUserHit(const RTCIntersectFunctionNArguments* args, unsigned i, const TraceRay& lane,
                   const Hit& hit) {
    RTCRayN* rays = RTCRayHitN_RayN(args->rayhit, args->N);
    RTCHitN* hits = RTCRayHitN_HitN(args->rayhit, args->N);
    const unsigned n = args->N;
    RTCRayN_tfar(rays, n, i) = static_cast<float>(std::max(lane.tMin, hit.t - TieTolerance(hit.t)));
    RTCHitN_primID(hits, n, i) = args->primID;
    RTCHitN_geomID(hits, n, i) = args->geomID;
    RTCHitN_instID(hits, n, i, 0) = args->context->instID[0];
    reinterpret_cast<const QueryContext*>(args->context)->userHits[RTCRayN_id(rays, n, i)] = hit;
}

// The nearest root of a shape in (tMin, tMax), as NearestRoot defines it.
template <class Shape>
using NearestRootFn = bool (*)(const Shape&, const Ray&, double tMin, double tMax, bool fromSurface,
                               double* t);
// The same for many rays of one shape: hit[i] and t[i] for queries[i].
template <class Shape>
using NearestRootsFn = void (*)(const Shape&, int count, const RootQuery* queries, bool* hit,
                                double* t);

template <class Shape, Roots (*RootsFn)(const Shape&, const Ray&)>
bool NearestOfRoots(const Shape& shape, const Ray& ray, double tMin, double tMax, bool fromSurface,
                    double* t) {
    return NearestRoot(RootsFn(shape, ray), tMin, tMax, fromSurface, t);
}

constexpr unsigned kMaxLanes = 16;  // Embree's widest packet

// The exact tests that the lanes of a packet (the bits of `lanes`) need against a primitive of
// one member, `prim`: its shape's test of them all at once (NearestManyFn), lanes of a packet
// being independent rays, or NearestFn for a lone one. Each lane's tMax is `reach(i)`.
struct LoneTests {
    unsigned count = 0;
    unsigned lane[kMaxLanes];
    RootQuery query[kMaxLanes];
    bool hit[kMaxLanes];
    double t[kMaxLanes];

    template <class Shape, NearestRootFn<Shape> NearestFn, NearestRootsFn<Shape> NearestManyFn,
              class Reach>
    void Run(const Shape& shape, int prim, const QueryContext* ctx, RTCRayN* rays, unsigned n,
             unsigned lanes, Reach reach) {
        for (unsigned i = 0; i < n; ++i) {
            if (!((lanes >> i) & 1u)) continue;
            const TraceRay& q = QueryOf(ctx, rays, n, i);
            const bool fromSurface = q.source == prim;
            if (fromSurface && q.sourceSkipped) continue;
            lane[count] = i;
            query[count++] = {&q.ray, q.tMin, reach(i), fromSurface};
        }
        if (count == 1)
            hit[0] = NearestFn(shape, *query[0].ray, query[0].tMin, query[0].tMax,
                               query[0].fromSurface, &t[0]);
        else if (count > 1)
            NearestManyFn(shape, static_cast<int>(count), query, hit, t);
    }
};

// A primitive of one member takes the packet's candidate lanes at once (LoneTests). A cluster's
// members are tested in turn for each lane, as Embree would test them as primitives of their
// own: a hit narrows the interval of the members after it.
template <class Shape, NearestRootFn<Shape> NearestFn, NearestRootsFn<Shape> NearestManyFn,
          bool kClustered>
void UserIntersect(const RTCIntersectFunctionNArguments* args) {
    const auto* data = static_cast<const UserGeometryData<Shape>*>(args->geometryUserPtr);
    const auto* ctx = reinterpret_cast<const QueryContext*>(args->context);
    RTCRayN* rays = RTCRayHitN_RayN(args->rayhit, args->N);
    const unsigned lanes = data->packetFilter.Candidates(args->primID, rays, args->N, args->valid);
    if constexpr (!kClustered) {
        const int prim = data->prims[args->primID];
        LoneTests tests;
        tests.Run<Shape, NearestFn, NearestManyFn>(
            (*data->shapes)[data->shapeIndex[args->primID]], prim, ctx, rays, args->N, lanes,
            [&](unsigned i) {
                const double tfar = RTCRayN_tfar(rays, args->N, i);
                return tfar + TieTolerance(tfar);
            });
        for (unsigned k = 0; k < tests.count; ++k)
            if (tests.hit[k])
                RecordUserHit(args, tests.lane[k], QueryOf(ctx, rays, args->N, tests.lane[k]),
                              Hit{tests.t[k], prim, 0.0f, 0.0f, false});
        return;
    }
    const unsigned begin = data->first[args->primID], end = data->first[args->primID + 1];
    for (unsigned i = 0; i < args->N; ++i) {
        if (!((lanes >> i) & 1u)) continue;
        const TraceRay& lane = QueryOf(ctx, rays, args->N, i);
        const double reach = RTCRayN_tfar(rays, args->N, i);
        const unsigned candidates =
            data->filter.Candidates(args->primID, lane.ray, lane.tMin, reach + TieTolerance(reach));
        for (unsigned m = begin; m < end; ++m) {
            const int prim = data->prims[m];
            const bool fromSurface = lane.source == prim;
            if (!((candidates >> (m - begin)) & 1u) && !fromSurface) continue;
            if (fromSurface && lane.sourceSkipped) continue;
            const double tfar = RTCRayN_tfar(rays, args->N, i);
            double t;
            if (NearestFn((*data->shapes)[data->shapeIndex[m]], lane.ray, lane.tMin,
                          tfar + TieTolerance(tfar), fromSurface, &t))
                RecordUserHit(args, i, lane, Hit{t, prim, 0.0f, 0.0f, false});
        }
    }
}

template <class Shape, NearestRootFn<Shape> NearestFn, NearestRootsFn<Shape> NearestManyFn,
          bool kClustered>
void UserOccluded(const RTCOccludedFunctionNArguments* args) {
    const auto* data = static_cast<const UserGeometryData<Shape>*>(args->geometryUserPtr);
    const auto* ctx = reinterpret_cast<const QueryContext*>(args->context);
    const unsigned lanes =
        data->packetFilter.Candidates(args->primID, args->ray, args->N, args->valid);
    auto block = [&](unsigned i, int prim) {
        RTCRayN_tfar(args->ray, args->N, i) = -std::numeric_limits<float>::infinity();
        if (ctx->occluders) ctx->occluders[RTCRayN_id(args->ray, args->N, i)] = prim;
    };
    if constexpr (!kClustered) {
        const int prim = data->prims[args->primID];
        LoneTests tests;
        tests.Run<Shape, NearestFn, NearestManyFn>(
            (*data->shapes)[data->shapeIndex[args->primID]], prim, ctx, args->ray, args->N, lanes,
            [&](unsigned i) { return RTCRayN_tfar(args->ray, args->N, i); });
        for (unsigned k = 0; k < tests.count; ++k)
            if (tests.hit[k]) block(tests.lane[k], prim);
        return;
    }
    const unsigned begin = data->first[args->primID], end = data->first[args->primID + 1];
    for (unsigned i = 0; i < args->N; ++i) {
        if (!((lanes >> i) & 1u)) continue;
        const TraceRay& lane = QueryOf(ctx, args->ray, args->N, i);
        const double tfar = RTCRayN_tfar(args->ray, args->N, i);
        const unsigned candidates =
            data->filter.Candidates(args->primID, lane.ray, lane.tMin, tfar);
        for (unsigned m = begin; m < end; ++m) {
            const int prim = data->prims[m];
            const bool fromSurface = lane.source == prim;
            if (!((candidates >> (m - begin)) & 1u) && !fromSurface) continue;
            if (fromSurface && lane.sourceSkipped) continue;
            double t;
            if (NearestFn((*data->shapes)[data->shapeIndex[m]], lane.ray, lane.tMin, tfar,
                          fromSurface, &t)) {
                block(i, prim);
                break;
            }
        }
    }
}

// Orders the points (and their shapes) so that every run of `clusterSize` from the first on
// lies close together: split at a multiple of clusterSize near the middle along the longest
// axis of their bounds, and so on down (as a BVH builder splits, not along a Morton curve,
// whose jumps put far-apart points in one run; docs/performance.md has the measurements).
void OrderForClusters(std::vector<std::pair<Vec3, int>>::iterator begin,
                      std::vector<std::pair<Vec3, int>>::iterator end, size_t clusterSize) {
    const size_t n = static_cast<size_t>(end - begin);
    if (n <= clusterSize) return;
    Bounds3 b;
    for (auto it = begin; it != end; ++it) b.Extend(it->first);
    const Vec3 extent = b.upper - b.lower;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0
                     : extent.y >= extent.z                       ? 1
                                                                  : 2;
    const size_t left = std::max<size_t>(1, (n / 2 + clusterSize / 2) / clusterSize) * clusterSize;
    const auto middle = begin + static_cast<long>(left);
    std::nth_element(begin, middle, end, [axis](const auto& a, const auto& c) {
        return a.first[axis] < c.first[axis];
    });
    OrderForClusters(begin, middle, clusterSize);
    OrderForClusters(middle, end, clusterSize);
}

void ComplexIntersect(const RTCIntersectFunctionNArguments* args) {
    const auto* data = static_cast<const ComplexGeometryData*>(args->geometryUserPtr);
    const auto* ctx = reinterpret_cast<const QueryContext*>(args->context);
    const int prim = data->prims[args->primID];
    RTCRayN* rays = RTCRayHitN_RayN(args->rayhit, args->N);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        const TraceRay& lane = QueryOf(ctx, rays, args->N, i);
        if (lane.source == prim && lane.sourceSkipped) continue;
        const double tfar = RTCRayN_tfar(rays, args->N, i);
        Hit hit;
        if (IntersectPrim(*data->scene, prim, lane.ray, lane.tMin, tfar + TieTolerance(tfar),
                          lane.source, &hit)) {
            RecordUserHit(args, i, lane, hit);
        }
    }
}

void ComplexOccluded(const RTCOccludedFunctionNArguments* args) {
    const auto* data = static_cast<const ComplexGeometryData*>(args->geometryUserPtr);
    const auto* ctx = reinterpret_cast<const QueryContext*>(args->context);
    const int prim = data->prims[args->primID];
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        const TraceRay& lane = QueryOf(ctx, args->ray, args->N, i);
        if (lane.source == prim && lane.sourceSkipped) continue;
        float& tfar = RTCRayN_tfar(args->ray, args->N, i);
        Hit hit;
        if (IntersectPrim(*data->scene, prim, lane.ray, lane.tMin, tfar, lane.source, &hit)) {
            tfar = -std::numeric_limits<float>::infinity();
            if (ctx->occluders) ctx->occluders[RTCRayN_id(args->ray, args->N, i)] = prim;
        }
    }
}

}  // namespace

struct EmbreeScene::Impl {
    const ShapeSet* rs = nullptr;
    // Embree reports errors through a callback, from inside its C API and on any of its
    // threads, which an exception must not cross: the first is kept, and thrown once Embree
    // has returned (Check).
    struct Errors {
        std::mutex mutex;
        std::string first;

        static void Record(void* self, RTCError code, const char* message) {
            auto* errors = static_cast<Errors*>(self);
            const std::lock_guard<std::mutex> lock(errors->mutex);
            if (errors->first.empty())
                errors->first = "Embree error " + std::to_string(static_cast<int>(code)) + ": " +
                                (message ? message : "");
        }
    } errors;

    void Check() {
        const std::lock_guard<std::mutex> lock(errors.mutex);
        if (!errors.first.empty()) throw std::runtime_error(errors.first);
    }
    // What Embree made, where it returns null on failure.
    template <class T>
    T Made(T handle) {
        if (handle) return handle;
        Check();
        throw std::runtime_error("Embree failed without saying why");
    }
    // The box of every top-level primitive but the largest: a ray that leaves the largest (a
    // ground polygon) and cannot meet it again meets nothing if it misses this box, and is
    // answered without Embree (most of tree's shadow rays leave its floor past the tree). A ray
    // leaving any other primitive starts inside every box that could cull it.
    Box allButLargest;
    int largest = -1;  // none when there is nothing else to bound

    // One pass: the largest box so far is kept apart from the union of the others.
    void BoundPrimitives() {
        Bounds3 largestBox, others;
        double largestSize = -1.0;
        auto extend = [&](const Bounds3& b) {
            others.Extend(b.lower);
            others.Extend(b.upper);
        };
        for (size_t i = 0; i < rs->prims.size(); ++i) {
            if (rs->prims[i].group >= 0) continue;
            const Bounds3 b = PrimBounds(*rs, static_cast<int>(i));
            const double size = glm::length(b.upper - b.lower);
            if (!(size >= 0.0)) continue;
            if (size <= largestSize) {
                extend(b);
                continue;
            }
            if (largest >= 0) extend(largestBox);
            largestSize = size;
            largest = static_cast<int>(i);
            largestBox = b;
        }
        if (!(others.lower.x <= others.upper.x)) {
            largest = -1;
            return;
        }
        // Padded as SetBounds pads for floats.
        const double pad = 1e-6 * std::max({glm::length(others.upper - others.lower),
                                            glm::length(others.lower), glm::length(others.upper)});
        allButLargest = {0.5 * (others.lower + others.upper),
                         0.5 * (others.upper - others.lower) + Vec3(pad)};
    }

    // False when q's ray can meet nothing (see allButLargest).
    bool MayMeet(const TraceRay& q) const {
        if (q.source != largest || !q.sourceSkipped) return true;
        const Roots box = BoxRoots(allButLargest, q.ray);
        return box.count == 2 && box.t[0] <= q.tMax && box.t[1] >= q.tMin;
    }
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;

    // Also when the constructor throws.
    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }

    UserGeometryData<Sphere> spheres;
    UserGeometryData<Box> boxes;
    UserGeometryData<Cone> cones;
    ComplexGeometryData complex;
    MeshData polygons, triangles;
    // Per Embree geometry ID: the mesh it is, or null for user geometry.
    std::vector<const MeshData*> meshOf;

    // The primitive a user-geometry hit belongs to at the top level.
    int Top(unsigned geomID, unsigned primID, int prim) const {
        return complexGeometry == geomID ? complex.prims[primID] : prim;
    }
    unsigned complexGeometry = RTC_INVALID_GEOMETRY_ID;

    bool Plain(int prim) const {
        return rs->prims[prim].group < 0 && rs->prims[prim].transform < 0;
    }

    // The shapes outside groups and transformations as user geometry, in clusters of up to
    // `clusterSize` spatial neighbours (see OrderForClusters) when above 1.
    template <class Shape, Bounds3 (*BoundsFn)(const Shape&), NearestRootFn<Shape> NearestFn,
              NearestRootsFn<Shape> NearestManyFn>
    void AddUser(UserGeometryData<Shape>* data, const std::vector<Shape>& shapes,
                 const std::vector<int>& prims, unsigned clusterSize) {
        data->shapes = &shapes;
        for (size_t i = 0; i < shapes.size(); ++i)
            if (Plain(prims[i])) data->shapeIndex.push_back(static_cast<int>(i));
        if (data->shapeIndex.empty()) return;
        if (clusterSize > 1) {
            std::vector<std::pair<Vec3, int>> order;
            for (int i : data->shapeIndex) {
                const Bounds3 b = BoundsFn(shapes[i]);
                order.emplace_back(0.5 * (b.lower + b.upper), i);
            }
            OrderForClusters(order.begin(), order.end(), clusterSize);
            for (size_t k = 0; k < order.size(); ++k) {
                data->shapeIndex[k] = order[k].second;
                if (k % clusterSize == 0) data->first.push_back(static_cast<unsigned>(k));
                data->filter.Add(shapes[order[k].second], k % clusterSize == 0);
            }
            data->first.push_back(static_cast<unsigned>(order.size()));
        }
        for (int i : data->shapeIndex) data->prims.push_back(prims[i]);
        if (data->first.empty())
            for (int i : data->shapeIndex) data->packetFilter.Add(shapes[i]);
        RTCGeometry geom = Made(rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER));
        rtcSetGeometryUserPrimitiveCount(geom, data->Primitives());
        rtcSetGeometryUserData(geom, data);
        rtcSetGeometryBoundsFunction(
            geom,
            [](const RTCBoundsFunctionArguments* args) {
                const tsan::IgnoredAccesses readsTheSceneOnly;
                const auto* d = static_cast<const UserGeometryData<Shape>*>(args->geometryUserPtr);
                Bounds3 b;
                for (unsigned m = d->Begin(args->primID); m < d->End(args->primID); ++m) {
                    const Bounds3 member = BoundsFn((*d->shapes)[d->shapeIndex[m]]);
                    b.Extend(member.lower);
                    b.Extend(member.upper);
                }
                SetBounds(b, args->bounds_o);
            },
            nullptr);
        const bool clustered = !data->first.empty();
        rtcSetGeometryIntersectFunction(
            geom, clustered ? &UserIntersect<Shape, NearestFn, NearestManyFn, true>
                            : &UserIntersect<Shape, NearestFn, NearestManyFn, false>);
        rtcSetGeometryOccludedFunction(
            geom, clustered ? &UserOccluded<Shape, NearestFn, NearestManyFn, true>
                            : &UserOccluded<Shape, NearestFn, NearestManyFn, false>);
        Attach(geom, nullptr);
    }

    void AddComplex() {
        complex.scene = rs;
        for (int p : rs->complexPrims) complex.prims.push_back(p);
        if (complex.prims.empty()) return;
        RTCGeometry geom = Made(rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER));
        rtcSetGeometryUserPrimitiveCount(geom, static_cast<unsigned>(complex.prims.size()));
        rtcSetGeometryUserData(geom, &complex);
        rtcSetGeometryBoundsFunction(
            geom,
            [](const RTCBoundsFunctionArguments* args) {
                const tsan::IgnoredAccesses readsTheSceneOnly;
                const auto* d = static_cast<const ComplexGeometryData*>(args->geometryUserPtr);
                SetBounds(PrimBounds(*d->scene, d->prims[args->primID]), args->bounds_o);
            },
            nullptr);
        rtcSetGeometryIntersectFunction(geom, &ComplexIntersect);
        rtcSetGeometryOccludedFunction(geom, &ComplexOccluded);
        complexGeometry = Attach(geom, nullptr);
    }

    void AddMesh(MeshData* data, const TriangleMesh& mesh) {
        data->scene = rs;
        data->mesh = &mesh;
        for (size_t i = 0; i < mesh.indices.size(); ++i)
            if (rs->prims[mesh.prim[i]].group < 0)
                data->triangle.push_back(static_cast<std::uint32_t>(i));
        if (data->triangle.empty()) return;
        RTCGeometry geom = Made(rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE));
        // The mesh's own buffers where Embree can read them as they are (48 B per triangle not
        // copied): the vertices when their vector has the spare element Embree's 16-byte loads
        // read past the last one, the indices when no triangle belongs to a group.
        constexpr size_t kVertex = 3 * sizeof(float), kTriangle = 3 * sizeof(std::uint32_t);
        if (mesh.vertices.capacity() > mesh.vertices.size()) {
            rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                       mesh.vertices.data(), 0, kVertex, mesh.vertices.size());
        } else {
            auto* v = static_cast<float*>(
                Made(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                             kVertex, mesh.vertices.size() + 1)));
            std::memcpy(v, mesh.vertices.data(), mesh.vertices.size() * kVertex);
        }
        if (data->triangle.size() == mesh.indices.size()) {
            rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                       mesh.indices.data(), 0, kTriangle, mesh.indices.size());
        } else {
            auto* idx = static_cast<std::uint32_t*>(
                Made(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                             kTriangle, data->triangle.size())));
            for (size_t i = 0; i < data->triangle.size(); ++i)
                std::memcpy(idx + 3 * i, mesh.indices[data->triangle[i]].data(), kTriangle);
        }
        if (rs->oneSidedMeshes) {
            rtcSetGeometryUserData(geom, data);
            rtcSetGeometryIntersectFilterFunction(geom, &CullBackfaces);
            rtcSetGeometryOccludedFilterFunction(geom, &CullBackfaces);
        }
        Attach(geom, data);
    }

    // Embree's answer for query q as a Hit. Returns false when there is none, and sets `again`
    // when the ray found the mesh primitive it leaves from and must go on past it.
    bool Resolve(const TraceRay& q, const EmbreeHit& rh, const Hit& userHit, Hit* hit,
                 bool* again) const {
        *again = false;
        if (rh.geomID == RTC_INVALID_GEOMETRY_ID) return false;
        const MeshData* mesh = meshOf[rh.geomID];
        if (!mesh) {  // user geometry: the hit it recorded (RecordUserHit)
            *hit = userHit;
            hit->top = Top(rh.geomID, rh.primID, hit->prim);
            return true;
        }
        const std::uint32_t triangle = mesh->triangle[rh.primID];
        *hit = {0.0, mesh->mesh->prim[triangle], rh.u, rh.v, false};
        hit->top = hit->prim;
        if (hit->prim == q.source && q.sourceSkipped) {
            *again = true;
            return false;
        }
        // Embree measured from the float (and possibly offset) origin; re-solve the plane of the
        // triangle from the exact origin.
        const auto& idx = mesh->mesh->indices[triangle];
        const auto& vx = mesh->mesh->vertices;
        const Vec3 v0(vx[idx[0]]), v1(vx[idx[1]]), v2(vx[idx[2]]);
        const Vec3 n = glm::cross(v1 - v0, v2 - v0);
        const double denom = glm::dot(q.ray.dir, n);
        hit->t = denom != 0.0 ? glm::dot(v0 - q.ray.org, n) / denom : rh.tfar;
        return true;
    }

    unsigned Attach(RTCGeometry geom, const MeshData* mesh) {
        rtcCommitGeometry(geom);
        const unsigned id = rtcAttachGeometry(scene, geom);
        rtcReleaseGeometry(geom);
        if (meshOf.size() <= id) meshOf.resize(id + 1, nullptr);
        meshOf[id] = mesh;
        return id;
    }
};

double UserBoxDepth(const ShapeSet& rs) {
    Bounds3 all;
    double volume = 0.0;
    for (size_t i = 0; i < rs.prims.size(); ++i) {
        const Prim& prim = rs.prims[i];
        if (prim.group >= 0 || IsMesh(prim.kind)) continue;
        const Bounds3 b = PrimBounds(rs, static_cast<int>(i));
        const Vec3 extent = b.upper - b.lower;
        if (!(extent.x >= 0.0 && extent.y >= 0.0 && extent.z >= 0.0)) continue;
        volume += extent.x * extent.y * extent.z;
        all.Extend(b.lower);
        all.Extend(b.upper);
    }
    const Vec3 extent = all.upper - all.lower;
    const double unionVolume = extent.x * extent.y * extent.z;
    return unionVolume > 0.0 && std::isfinite(unionVolume + volume) ? volume / unionVolume : 0.0;
}

namespace {

// Where the user primitives' boxes pile up (shells: spheres on a spiral, each overlapping its
// neighbours almost wholly) a ray enters dozens of boxes before its hit, and Embree's tests of
// boxes that are nearly each other decide nothing. There the shapes become primitives in
// clusters of eight neighbours, tested in one call (spheres side by side first, see
// ClusterFilter). Where boxes are apart, clusters only add tests, so only piled-up scenes get
// them (docs/performance.md, "Measurements behind the code").
unsigned ClusterSize(const ShapeSet& rs) {
    constexpr double kPiledUp = 8.0;
    return UserBoxDepth(rs) > kPiledUp ? SphereBlock::kSize : 1;
}

}  // namespace

EmbreeScene::EmbreeScene(const ShapeSet& rs) : impl_(std::make_unique<Impl>()) {
    impl_->rs = &rs;
    {
        // Embree's own settings, strings that its BVH build compares on TBB's workers through
        // libstdc++: not ours to check (tsan::IgnoredAccesses).
        const tsan::IgnoredAccesses embreeOwn;
        impl_->device = rtcNewDevice(nullptr);
    }
    if (!impl_->device) throw std::runtime_error("cannot create the Embree device");
    rtcSetDeviceErrorFunction(impl_->device, &Impl::Errors::Record, &impl_->errors);
    impl_->scene = impl_->Made(rtcNewScene(impl_->device));
    rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
    const unsigned cluster = ClusterSize(rs);
    impl_->AddUser<Sphere, SphereBounds, SphereNearestRoot, SphereNearestRoots>(
        &impl_->spheres, rs.spheres, rs.spherePrim, cluster);
    impl_->AddUser<Box, BoxBounds, NearestOfRoots<Box, BoxRoots>, BoxNearestRoots>(
        &impl_->boxes, rs.boxes, rs.boxPrim, cluster);
    impl_->AddUser<Cone, ConeBounds, ConeNearestRoot, ConeNearestRoots>(&impl_->cones, rs.cones,
                                                                        rs.conePrim, cluster);
    impl_->AddComplex();
    impl_->AddMesh(&impl_->polygons, rs.polygonMesh);
    impl_->AddMesh(&impl_->triangles, rs.triangleMesh);
    rtcCommitScene(impl_->scene);
    impl_->Check();
    impl_->BoundPrimitives();
}

EmbreeScene::~EmbreeScene() = default;

void EmbreeScene::PrepareThread() const {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

namespace {

// The floats Embree takes for a query: its origin (moved off a triangle it leaves), direction
// and interval. These helpers run once per ray of every query, so they are always inlined into
// the query loops.
struct FloatRay {
    __m128 org, dir;  // lane 3 zero
    float tnear, tfar;
};
// A ray Embree takes that meets nothing: its interval is empty (and it is not blocked either,
// since tfar stays >= 0).
FloatRay MeetingNothing() {
    return {_mm_setzero_ps(), _mm_set_ps(0.0f, 1.0f, 0.0f, 0.0f),
            std::numeric_limits<float>::infinity(), 0.0f};
}

[[gnu::always_inline]] inline FloatRay ToFloatRay(const TraceRay& q) {
    FloatRay f;
    f.org = ToFloats(q.ray.org);
    if (q.offsetNormal != Vec3(0.0)) f.org = OffsetOrigin(f.org, ToFloats(q.offsetNormal));
    f.dir = ToFloats(q.ray.dir);
    f.tnear = static_cast<float>(q.tMin);
    f.tfar = q.tMax >= 3e38 ? std::numeric_limits<float>::infinity() : static_cast<float>(q.tMax);
    // Embree rejects (and its Debian build aborts on) a ray with a coordinate beyond 1.8e18 or
    // not a number. A degenerate shading point can make one; it meets nothing instead.
    const __m128 largest = _mm_set1_ps(1.844e18f);  // Embree's FLT_LARGE
    const __m128 absMask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    const int inRange = _mm_movemask_ps(_mm_cmple_ps(_mm_and_ps(f.org, absMask), largest)) &
                        _mm_movemask_ps(_mm_cmple_ps(_mm_and_ps(f.dir, absMask), largest));
    if ((inRange & 7) != 7 || std::isnan(f.tnear) || std::isnan(f.tfar)) return MeetingNothing();
    return f;
}

[[gnu::always_inline]] inline void FillRay(const TraceRay& q, unsigned id, RTCRay* r) {
    const FloatRay f = ToFloatRay(q);
    _mm_storeu_ps(&r->org_x, f.org);  // lane 3 lands in tnear, set below
    _mm_storeu_ps(&r->dir_x, f.dir);  // lane 3 (zero) is the time
    r->tnear = f.tnear;
    r->tfar = f.tfar;
    r->mask = 0xFFFFFFFFu;
    r->id = id;
    r->flags = 0;
}

// The parts of a packet of 16 that no query changes: each lane's id is its place in the batch.
void StartPacket(RTCRayHit16* p, unsigned firstId) {
    for (unsigned l = 0; l < 16; ++l) {
        p->ray.time[l] = 0.0f;
        p->ray.mask[l] = 0xFFFFFFFFu;
        p->ray.id[l] = firstId + l;
        p->ray.flags[l] = 0;
    }
}

// Lanes l to l + 3 of a packet of 16 as FillRay fills single rays, their hits not found yet:
// the four rays' coordinates transposed into the packet's rows, four lanes to a store.
[[gnu::always_inline]] inline void FillLanes(const FloatRay* f, RTCRayHit16* p, int l) {
    __m128 x = f[0].org, y = f[1].org, z = f[2].org, w = f[3].org;
    _MM_TRANSPOSE4_PS(x, y, z, w);
    _mm_store_ps(&p->ray.org_x[l], x);
    _mm_store_ps(&p->ray.org_y[l], y);
    _mm_store_ps(&p->ray.org_z[l], z);
    x = f[0].dir, y = f[1].dir, z = f[2].dir, w = f[3].dir;
    _MM_TRANSPOSE4_PS(x, y, z, w);
    _mm_store_ps(&p->ray.dir_x[l], x);
    _mm_store_ps(&p->ray.dir_y[l], y);
    _mm_store_ps(&p->ray.dir_z[l], z);
    _mm_store_ps(&p->ray.tnear[l], _mm_setr_ps(f[0].tnear, f[1].tnear, f[2].tnear, f[3].tnear));
    _mm_store_ps(&p->ray.tfar[l], _mm_setr_ps(f[0].tfar, f[1].tfar, f[2].tfar, f[3].tfar));
    const __m128i invalid = _mm_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
    _mm_store_si128(reinterpret_cast<__m128i*>(&p->hit.geomID[l]), invalid);
    _mm_store_si128(reinterpret_cast<__m128i*>(&p->hit.instID[0][l]), invalid);
}

}  // namespace

bool EmbreeScene::Intersect(const TraceRay& q, Hit* hit) const {
    UserHits<1> user;
    QueryContext ctx{{}, &q, user.hits, nullptr};
    rtcInitIntersectContext(&ctx.base);
    RTCRayHit rh;
    FillRay(q, 0, &rh.ray);
    // A ray leaving a flat primitive must not find it again; the origin offset makes that
    // rare, and this loop makes it impossible.
    for (int attempt = 0; attempt < 4; ++attempt) {
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(impl_->scene, &ctx.base, &rh);
        bool again;
        if (impl_->Resolve(q, HitOf(rh), user.hits[0], hit, &again)) return true;
        if (!again) return false;
        rh.ray.tnear = std::nextafter(rh.ray.tfar, std::numeric_limits<float>::infinity());
        rh.ray.tfar =
            q.tMax >= 3e38 ? std::numeric_limits<float>::infinity() : static_cast<float>(q.tMax);
    }
    return false;
}

// In packets of 16 (rtcIntersectNM), which the sampler fills with its 4x4 squares of eye rays
// (render/sampler.cpp): Embree traverses each as one packet (two on AVX2) from the SoA rays as
// given, where a stream of single rays (rtcIntersect1M) is first gathered into packets.
void EmbreeScene::IntersectCoherent(const TraceRay* queries, int count, Hit* hits,
                                    bool* found) const {
    constexpr int kStream = 64, kLanes = 16, kPackets = kStream / kLanes;
    alignas(64) RTCRayHit16 packets[kPackets];
    for (int k = 0; k < kPackets; ++k) StartPacket(&packets[k], static_cast<unsigned>(k * kLanes));
    UserHits<kStream> user;
    const FloatRay none = MeetingNothing();
    for (int start = 0; start < count; start += kStream) {
        const int n = std::min(kStream, count - start);
        QueryContext ctx{{}, queries + start, user.hits, nullptr};
        rtcInitIntersectContext(&ctx.base);
        ctx.base.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        const int used = (n + kLanes - 1) / kLanes;  // the last one's spare lanes meet nothing
        for (int i = 0; i < used * kLanes; i += 4) {
            FloatRay f[4];
            for (int j = 0; j < 4; ++j)
                f[j] = i + j < n ? ToFloatRay(queries[start + i + j]) : none;
            FillLanes(f, &packets[i / kLanes], i % kLanes);
        }
        rtcIntersectNM(impl_->scene, &ctx.base, reinterpret_cast<RTCRayHitN*>(packets), kLanes,
                       static_cast<unsigned>(used), sizeof(RTCRayHit16));
        for (int i = 0; i < n; ++i) {
            bool again;
            Hit& hit = hits[start + i];
            found[start + i] =
                impl_->Resolve(queries[start + i], HitOf(packets[i / kLanes], i % kLanes),
                               user.hits[i], &hit, &again);
            if (again) found[start + i] = Intersect(queries[start + i], &hit);
        }
    }
}

void EmbreeScene::OccludedCoherent(const TraceRay* queries, int count,
                                   OcclusionResult* results) const {
    constexpr int kStream = 64;
    RTCRay rays[kStream];
    int occluders[kStream];
    for (int start = 0; start < count; start += kStream) {
        const int n = std::min(kStream, count - start);
        QueryContext ctx{{}, queries + start, nullptr, occluders};
        rtcInitIntersectContext(&ctx.base);
        ctx.base.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        // Only the rays that may meet something go to Embree (as in Occluded), each with the
        // index of its query as its id.
        unsigned live = 0;
        for (int i = 0; i < n; ++i) {
            results[start + i] = {};
            occluders[i] = -1;
            if (impl_->MayMeet(queries[start + i]))
                FillRay(queries[start + i], static_cast<unsigned>(i), &rays[live++]);
        }
        rtcOccluded1M(impl_->scene, &ctx.base, rays, live, sizeof(RTCRay));
        for (unsigned m = 0; m < live; ++m)
            results[start + rays[m].id] = {rays[m].tfar < 0.0f, occluders[rays[m].id]};
    }
}

bool EmbreeScene::Occluded(const TraceRay& q, int* occluder) const {
    if (!impl_->MayMeet(q)) return false;
    QueryContext ctx{{}, &q, nullptr, occluder};
    rtcInitIntersectContext(&ctx.base);
    RTCRay ray;
    FillRay(q, 0, &ray);
    rtcOccluded1(impl_->scene, &ctx.base, &ray);
    return ray.tfar < 0.0f;
}

}  // namespace sfft
