// The kernel limit of a render: the rate at which the scene's own rays are answered, with no
// shading, textures or secondary rays. The rays are the renderer's primary rays through the
// pixel corners and one shadow ray per eye hit towards the first light. Two kinds of query
// sit side by side:
//
// - the renderer's own path, src/embree/embree_scene.h: `EmbreeScene::Intersect` one ray at a
//   time (BM_EyeRays, BM_EyeAndShadowRays, as before: they make each ray as they go, the
//   camera's RayThrough and the shadow ray's set-up), and on the rays in the order a render
//   walks its corners (render/sampler.cpp: per band of 16 rows its edge row alone, then
//   strips of up to 4 rows that end at multiples of 4, each in 4x4 squares, up to 64 corners
//   to a batch) `IntersectCoherent` on each batch (the eye-ray path renders take), `Occluded`
//   on each shadow ray and `OccludedCoherent` on each batch's shadow rays (as a render's eye
//   hits send theirs); the render's coverage culling aside, every corner is traced;
// - pure Embree on the same rays and the same geometry (BM_Pure*): a scene of its own with
//   native triangle meshes for the ShapeSet's polygon and triangle meshes and user geometry
//   for the plain spheres and cones (open truncated cones and cylinders), with float
//   ray-sphere and ray-cone tests written here (scalar; `_Sse` variants test four lanes at a
//   time with SSE in the same arithmetic); traced with `rtcIntersect1` one ray at a time,
//   `rtcIntersect1M` over whole rows, `rtcIntersect16` over 4x4 tiles of corners and
//   `rtcIntersectNM` (N = 16) over a row of such tiles, and the shadow rays with
//   `rtcOccluded1` and `rtcOccluded1M` over each strip's in the renderer's walk (one stream
//   of up to 4 rows' rays, where the renderer's are a batch's); every stream and packet query
//   with RTC_INTERSECT_CONTEXT_FLAG_COHERENT. Boxes and the complex primitives (transformed
//   quadrics, glyphs, patches, CSG trees and lists) are left out of the pure scene: the bench
//   says how many on stderr, and the agreement with the renderer shows what that changes.
//
// The project's rule that src/embree alone talks to Embree is about the renderer; this file
// measures Embree itself, so it calls the API directly.
//
// At start the bench checks that the pure variants find the same hits ray by ray (geometry,
// primitive and the float t), and counts how many of the renderer's answers they agree with
// (the renderer has its own rules: double-precision quadrics, ties won by quadrics, rays never
// meeting the primitive they leave): all on stderr. A full render's Mrays/s (sfftrace --stats)
// over these rates is its share of the kernel limit.
//
//   SFFTRACE_BENCH_SCENE=scene.sff SFFTRACE_BENCH_SIZE=1024 build/bench/raw_rays
//
// The image is SIZE x SIZE pixels, (SIZE + 1)^2 corner rays, traced by TBB in blocks of 4 rows
// (pure Embree) or the renderer's strips; the argument of each benchmark is the thread count. Every
// benchmark but the two oldest takes its rays made beforehand (in double for the renderer, their
// floats for pure Embree), so it times the queries and filling their rays only. The pure scene has
// the renderer's scene flags (RTC_SCENE_FLAG_ROBUST, build quality high), so the two differ only in
// the query path; SFFTRACE_BENCH_ROBUST=0 builds it with Embree's defaults.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <emmintrin.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "embree/embree_scene.h"
#include "geometry/aggregate.h"
#include "geometry/shapes.h"
#include "render/camera.h"
#include "render/render_scene.h"
#include "render/sampler.h"
#include "render/tracer.h"
#include "sff/reader.h"

namespace {

using namespace sfft;

constexpr float kInf = std::numeric_limits<float>::infinity();
// Tiles of kTile x kTile corners: Embree's 16-wide packets, the renderer's squares.
constexpr int kTile = 4;
constexpr int kBatch = Tracer::kEyeBatch;  // the renderer's batch of eye rays

std::string EnvOr(const char* name, const char* fallback) {
    const char* value = std::getenv(name);
    return value && *value ? value : fallback;
}

// ---------------------------------------------------------------------------------------------
// The pure scene's spheres and cones: user geometry over float quadrics.

struct FloatSphere {
    float x, y, z, r;
};

// An open truncated cone or cylinder, as the renderer's Cone (geometry/cone.h) in float: the
// base point, the unit axis w from the base to the apex, the height along it, the base radius
// and the radius change per unit of height.
struct FloatCone {
    float x, y, z;
    float wx, wy, wz;
    float height, r, slope;
};

// The float primitives of one user geometry, by Embree primID.
template <class Shape>
struct UserData {
    std::vector<Shape> shapes;
    std::vector<int> prims;  // the ShapeSet primitive of each
    // Whether the callbacks test packets four lanes at a time with SSE; switched between
    // benchmarks, never during one.
    std::atomic<bool> simd{false};
};

// The nearest root of the sphere in (tnear, tfar), in float. The geometric form (Ray Tracing
// Gems ch. 7): the squared half chord r^2 - |l|^2 from the ray's closest approach l, without
// the cancellation of b^2 - ac. Evaluated left to right; Sphere4 does the same operations.
inline bool SphereHit(const FloatSphere& s, float ox, float oy, float oz, float dx, float dy,
                      float dz, float tnear, float tfar, float* t) {
    const float fx = ox - s.x, fy = oy - s.y, fz = oz - s.z;
    const float a = dx * dx + dy * dy + dz * dz;
    const float b = (fx * dx + fy * dy + fz * dz) / a;
    const float lx = fx - b * dx, ly = fy - b * dy, lz = fz - b * dz;
    const float h = s.r * s.r - (lx * lx + ly * ly + lz * lz);
    if (!(h >= 0.0f)) return false;
    const float q = std::sqrt(h / a);
    const float t0 = -b - q, t1 = -b + q;
    if (t0 > tnear && t0 < tfar) {
        *t = t0;
        return true;
    }
    if (t1 > tnear && t1 < tfar) {
        *t = t1;
        return true;
    }
    return false;
}

// SphereHit on four lanes: the mask of lanes hit, and their t.
inline __m128 Sphere4(const FloatSphere& s, __m128 ox, __m128 oy, __m128 oz, __m128 dx, __m128 dy,
                      __m128 dz, __m128 tnear, __m128 tfar, __m128* t) {
    const __m128 fx = _mm_sub_ps(ox, _mm_set1_ps(s.x));
    const __m128 fy = _mm_sub_ps(oy, _mm_set1_ps(s.y));
    const __m128 fz = _mm_sub_ps(oz, _mm_set1_ps(s.z));
    const __m128 a =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
    const __m128 b = _mm_div_ps(
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(fx, dx), _mm_mul_ps(fy, dy)), _mm_mul_ps(fz, dz)), a);
    const __m128 lx = _mm_sub_ps(fx, _mm_mul_ps(b, dx));
    const __m128 ly = _mm_sub_ps(fy, _mm_mul_ps(b, dy));
    const __m128 lz = _mm_sub_ps(fz, _mm_mul_ps(b, dz));
    const __m128 h = _mm_sub_ps(
        _mm_set1_ps(s.r * s.r),
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(lx, lx), _mm_mul_ps(ly, ly)), _mm_mul_ps(lz, lz)));
    const __m128 line = _mm_cmpge_ps(h, _mm_setzero_ps());
    const __m128 q = _mm_sqrt_ps(_mm_div_ps(h, a));
    const __m128 minusB = _mm_xor_ps(b, _mm_set1_ps(-0.0f));
    const __m128 t0 = _mm_sub_ps(minusB, q), t1 = _mm_add_ps(minusB, q);
    const __m128 in0 =
        _mm_and_ps(line, _mm_and_ps(_mm_cmpgt_ps(t0, tnear), _mm_cmplt_ps(t0, tfar)));
    const __m128 in1 = _mm_andnot_ps(
        in0, _mm_and_ps(line, _mm_and_ps(_mm_cmpgt_ps(t1, tnear), _mm_cmplt_ps(t1, tfar))));
    *t = _mm_or_ps(_mm_and_ps(in0, t0), _mm_and_ps(in1, t1));
    return _mm_or_ps(in0, in1);
}

// The sphere's outward normal at the hit point p, unnormalised.
inline void SphereNormal(const FloatSphere& s, float px, float py, float pz, float n[3]) {
    n[0] = px - s.x;
    n[1] = py - s.y;
    n[2] = pz - s.z;
}
inline void SphereNormal4(const FloatSphere& s, __m128 px, __m128 py, __m128 pz, __m128 n[3]) {
    n[0] = _mm_sub_ps(px, _mm_set1_ps(s.x));
    n[1] = _mm_sub_ps(py, _mm_set1_ps(s.y));
    n[2] = _mm_sub_ps(pz, _mm_set1_ps(s.z));
}

// The nearest root of the cone in (tnear, tfar), in float: a crossing of the quadric
// x^2 + y^2 = (r0 + s z)^2 of the cone's frame between the base and apex planes, solved as the
// renderer's ConeRoots solves it in double. Relative to the base, from the ray's point nearest
// the middle of the axis: from the eye, many radii away, the quadratic's coefficients would
// cancel to a few bits in float. The frame's x and y are never formed: the parts of the start
// and direction across w give their dot products. The stable roots q / a and k / q: where a is
// 0 (a ray along a generator) k / q is the one root and q / a is infinite or NaN, out of range.
// Evaluated left to right; Cone4 does the same operations.
inline bool ConeHit(const FloatCone& c, float ox, float oy, float oz, float dx, float dy, float dz,
                    float tnear, float tfar, float* t) {
    const float half = 0.5f * c.height;
    const float mx = c.x + half * c.wx - ox, my = c.y + half * c.wy - oy,
                mz = c.z + half * c.wz - oz;
    const float shift = (mx * dx + my * dy + mz * dz) / (dx * dx + dy * dy + dz * dz);
    const float fx = ox + shift * dx - c.x, fy = oy + shift * dy - c.y, fz = oz + shift * dz - c.z;
    const float fw = fx * c.wx + fy * c.wy + fz * c.wz;  // the start's z
    const float dw = dx * c.wx + dy * c.wy + dz * c.wz;  // the direction's
    const float px = fx - fw * c.wx, py = fy - fw * c.wy, pz = fz - fw * c.wz;
    const float qx = dx - dw * c.wx, qy = dy - dw * c.wy, qz = dz - dw * c.wz;
    const float r = c.r + c.slope * fw;
    // a t^2 + 2 h t + k = 0.
    const float a = (qx * qx + qy * qy + qz * qz) - c.slope * c.slope * dw * dw;
    const float h = (px * qx + py * qy + pz * qz) - c.slope * dw * r;
    const float k = (px * px + py * py + pz * pz) - r * r;
    const float disc = h * h - a * k;
    if (!(disc >= 0.0f)) return false;
    const float q = -(h + std::copysign(std::sqrt(disc), h));
    const float t0 = q / a, t1 = k / q;
    // Ordered as _mm_min_ps and _mm_max_ps order them, a NaN included.
    const float roots[2] = {t0 < t1 ? t0 : t1, t0 > t1 ? t0 : t1};
    for (const float root : roots) {
        const float z = fw + root * dw, along = root + shift;
        if (z >= 0.0f && z <= c.height && along > tnear && along < tfar) {
            *t = along;
            return true;
        }
    }
    return false;
}

// ConeHit on four lanes: the mask of lanes hit, and their t.
inline __m128 Cone4(const FloatCone& c, __m128 ox, __m128 oy, __m128 oz, __m128 dx, __m128 dy,
                    __m128 dz, __m128 tnear, __m128 tfar, __m128* t) {
    const float half = 0.5f * c.height;
    const __m128 wx = _mm_set1_ps(c.wx), wy = _mm_set1_ps(c.wy), wz = _mm_set1_ps(c.wz);
    const __m128 mx = _mm_sub_ps(_mm_set1_ps(c.x + half * c.wx), ox);
    const __m128 my = _mm_sub_ps(_mm_set1_ps(c.y + half * c.wy), oy);
    const __m128 mz = _mm_sub_ps(_mm_set1_ps(c.z + half * c.wz), oz);
    const __m128 shift = _mm_div_ps(
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(mx, dx), _mm_mul_ps(my, dy)), _mm_mul_ps(mz, dz)),
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz)));
    const __m128 fx = _mm_sub_ps(_mm_add_ps(ox, _mm_mul_ps(shift, dx)), _mm_set1_ps(c.x));
    const __m128 fy = _mm_sub_ps(_mm_add_ps(oy, _mm_mul_ps(shift, dy)), _mm_set1_ps(c.y));
    const __m128 fz = _mm_sub_ps(_mm_add_ps(oz, _mm_mul_ps(shift, dz)), _mm_set1_ps(c.z));
    const __m128 fw =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(fx, wx), _mm_mul_ps(fy, wy)), _mm_mul_ps(fz, wz));
    const __m128 dw =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, wx), _mm_mul_ps(dy, wy)), _mm_mul_ps(dz, wz));
    const __m128 px = _mm_sub_ps(fx, _mm_mul_ps(fw, wx));
    const __m128 py = _mm_sub_ps(fy, _mm_mul_ps(fw, wy));
    const __m128 pz = _mm_sub_ps(fz, _mm_mul_ps(fw, wz));
    const __m128 qx = _mm_sub_ps(dx, _mm_mul_ps(dw, wx));
    const __m128 qy = _mm_sub_ps(dy, _mm_mul_ps(dw, wy));
    const __m128 qz = _mm_sub_ps(dz, _mm_mul_ps(dw, wz));
    const __m128 slope = _mm_set1_ps(c.slope);
    const __m128 r = _mm_add_ps(_mm_set1_ps(c.r), _mm_mul_ps(slope, fw));
    const __m128 a = _mm_sub_ps(
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(qx, qx), _mm_mul_ps(qy, qy)), _mm_mul_ps(qz, qz)),
        _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(c.slope * c.slope), dw), dw));
    const __m128 h = _mm_sub_ps(
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(px, qx), _mm_mul_ps(py, qy)), _mm_mul_ps(pz, qz)),
        _mm_mul_ps(_mm_mul_ps(slope, dw), r));
    const __m128 k = _mm_sub_ps(
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(px, px), _mm_mul_ps(py, py)), _mm_mul_ps(pz, pz)),
        _mm_mul_ps(r, r));
    const __m128 disc = _mm_sub_ps(_mm_mul_ps(h, h), _mm_mul_ps(a, k));
    const __m128 line = _mm_cmpge_ps(disc, _mm_setzero_ps());
    const __m128 sign = _mm_set1_ps(-0.0f);
    // std::copysign(std::sqrt(disc), h): the root's sign bit cleared, then set from h.
    const __m128 signedRoot =
        _mm_or_ps(_mm_andnot_ps(sign, _mm_sqrt_ps(disc)), _mm_and_ps(sign, h));
    const __m128 q = _mm_xor_ps(_mm_add_ps(h, signedRoot), sign);
    const __m128 t0 = _mm_div_ps(q, a), t1 = _mm_div_ps(k, q);
    const __m128 near = _mm_min_ps(t0, t1), far = _mm_max_ps(t0, t1);
    const __m128 height = _mm_set1_ps(c.height);
    const auto inside = [&](__m128 candidate) {
        const __m128 z = _mm_add_ps(fw, _mm_mul_ps(candidate, dw));
        const __m128 along = _mm_add_ps(candidate, shift);
        return _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(z, _mm_setzero_ps()), _mm_cmple_ps(z, height)),
                          _mm_and_ps(_mm_cmpgt_ps(along, tnear), _mm_cmplt_ps(along, tfar)));
    };
    const __m128 inNear = _mm_and_ps(line, inside(near));
    const __m128 inFar = _mm_andnot_ps(inNear, _mm_and_ps(line, inside(far)));
    *t = _mm_add_ps(_mm_or_ps(_mm_and_ps(inNear, near), _mm_and_ps(inFar, far)), shift);
    return _mm_or_ps(inNear, inFar);
}

// The cone's outward normal at the hit point p, unnormalised: the gradient of
// x^2 + y^2 - r(z)^2, halved, as the renderer's ConeNormal.
inline void ConeNormal(const FloatCone& c, float px, float py, float pz, float n[3]) {
    const float fx = px - c.x, fy = py - c.y, fz = pz - c.z;
    const float z = fx * c.wx + fy * c.wy + fz * c.wz;
    const float along = z + (c.r + c.slope * z) * c.slope;
    n[0] = fx - along * c.wx;
    n[1] = fy - along * c.wy;
    n[2] = fz - along * c.wz;
}
inline void ConeNormal4(const FloatCone& c, __m128 px, __m128 py, __m128 pz, __m128 n[3]) {
    const __m128 wx = _mm_set1_ps(c.wx), wy = _mm_set1_ps(c.wy), wz = _mm_set1_ps(c.wz);
    const __m128 slope = _mm_set1_ps(c.slope);
    const __m128 fx = _mm_sub_ps(px, _mm_set1_ps(c.x));
    const __m128 fy = _mm_sub_ps(py, _mm_set1_ps(c.y));
    const __m128 fz = _mm_sub_ps(pz, _mm_set1_ps(c.z));
    const __m128 z =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(fx, wx), _mm_mul_ps(fy, wy)), _mm_mul_ps(fz, wz));
    const __m128 along =
        _mm_add_ps(z, _mm_mul_ps(_mm_add_ps(_mm_set1_ps(c.r), _mm_mul_ps(slope, z)), slope));
    n[0] = _mm_sub_ps(fx, _mm_mul_ps(along, wx));
    n[1] = _mm_sub_ps(fy, _mm_mul_ps(along, wy));
    n[2] = _mm_sub_ps(fz, _mm_mul_ps(along, wz));
}

inline __m128 Select(__m128 mask, __m128 a, __m128 b) {
    return _mm_or_ps(_mm_and_ps(mask, a), _mm_andnot_ps(mask, b));
}
inline void StoreMasked(float* p, __m128 mask, __m128 v) {
    _mm_storeu_ps(p, Select(mask, v, _mm_loadu_ps(p)));
}
inline void StoreMasked(unsigned* p, __m128 mask, unsigned v) {
    float* f = reinterpret_cast<float*>(p);
    StoreMasked(f, mask, _mm_castsi128_ps(_mm_set1_epi32(static_cast<int>(v))));
}
inline __m128 Active4(const int* valid) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(valid));
    return _mm_castsi128_ps(_mm_cmpeq_epi32(v, _mm_set1_epi32(-1)));
}

// The intersect callback of the user geometry of Shape: Hit and Normal on one lane at a time,
// or with the SSE switch on Hit4 and Normal4 on four.
template <class Shape, auto Hit, auto Hit4, auto Normal, auto Normal4>
void UserIntersect(const RTCIntersectFunctionNArguments* args) {
    const auto* data = static_cast<const UserData<Shape>*>(args->geometryUserPtr);
    const Shape& s = data->shapes[args->primID];
    const unsigned n = args->N;
    RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, n);
    RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, n);
    const unsigned inst = args->context->instID[0];
    unsigned i = 0;
    if (n >= 4 && data->simd.load(std::memory_order_relaxed)) {
        for (; i < n; i += 4) {
            const __m128 active = Active4(args->valid + i);
            if (_mm_movemask_ps(active) == 0) continue;
            const __m128 ox = _mm_loadu_ps(&RTCRayN_org_x(ray, n, i));
            const __m128 oy = _mm_loadu_ps(&RTCRayN_org_y(ray, n, i));
            const __m128 oz = _mm_loadu_ps(&RTCRayN_org_z(ray, n, i));
            const __m128 dx = _mm_loadu_ps(&RTCRayN_dir_x(ray, n, i));
            const __m128 dy = _mm_loadu_ps(&RTCRayN_dir_y(ray, n, i));
            const __m128 dz = _mm_loadu_ps(&RTCRayN_dir_z(ray, n, i));
            float* tfar = &RTCRayN_tfar(ray, n, i);
            __m128 t;
            const __m128 found = _mm_and_ps(
                active, Hit4(s, ox, oy, oz, dx, dy, dz, _mm_loadu_ps(&RTCRayN_tnear(ray, n, i)),
                             _mm_loadu_ps(tfar), &t));
            if (_mm_movemask_ps(found) == 0) continue;
            __m128 ng[3];
            Normal4(s, _mm_add_ps(ox, _mm_mul_ps(t, dx)), _mm_add_ps(oy, _mm_mul_ps(t, dy)),
                    _mm_add_ps(oz, _mm_mul_ps(t, dz)), ng);
            StoreMasked(tfar, found, t);
            StoreMasked(&RTCHitN_Ng_x(hit, n, i), found, ng[0]);
            StoreMasked(&RTCHitN_Ng_y(hit, n, i), found, ng[1]);
            StoreMasked(&RTCHitN_Ng_z(hit, n, i), found, ng[2]);
            StoreMasked(&RTCHitN_u(hit, n, i), found, _mm_setzero_ps());
            StoreMasked(&RTCHitN_v(hit, n, i), found, _mm_setzero_ps());
            StoreMasked(&RTCHitN_primID(hit, n, i), found, args->primID);
            StoreMasked(&RTCHitN_geomID(hit, n, i), found, args->geomID);
            StoreMasked(&RTCHitN_instID(hit, n, i, 0), found, inst);
        }
        return;
    }
    for (; i < n; ++i) {
        if (args->valid[i] != -1) continue;
        const float ox = RTCRayN_org_x(ray, n, i), oy = RTCRayN_org_y(ray, n, i),
                    oz = RTCRayN_org_z(ray, n, i);
        const float dx = RTCRayN_dir_x(ray, n, i), dy = RTCRayN_dir_y(ray, n, i),
                    dz = RTCRayN_dir_z(ray, n, i);
        float t;
        if (!Hit(s, ox, oy, oz, dx, dy, dz, RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), &t))
            continue;
        float ng[3];
        Normal(s, ox + t * dx, oy + t * dy, oz + t * dz, ng);
        RTCRayN_tfar(ray, n, i) = t;
        RTCHitN_Ng_x(hit, n, i) = ng[0];
        RTCHitN_Ng_y(hit, n, i) = ng[1];
        RTCHitN_Ng_z(hit, n, i) = ng[2];
        RTCHitN_u(hit, n, i) = 0.0f;
        RTCHitN_v(hit, n, i) = 0.0f;
        RTCHitN_primID(hit, n, i) = args->primID;
        RTCHitN_geomID(hit, n, i) = args->geomID;
        RTCHitN_instID(hit, n, i, 0) = inst;
    }
}

// The occluded callback of the user geometry of Shape, as UserIntersect.
template <class Shape, auto Hit, auto Hit4>
void UserOccluded(const RTCOccludedFunctionNArguments* args) {
    const auto* data = static_cast<const UserData<Shape>*>(args->geometryUserPtr);
    const Shape& s = data->shapes[args->primID];
    const unsigned n = args->N;
    RTCRayN* ray = args->ray;
    unsigned i = 0;
    if (n >= 4 && data->simd.load(std::memory_order_relaxed)) {
        for (; i < n; i += 4) {
            const __m128 active = Active4(args->valid + i);
            if (_mm_movemask_ps(active) == 0) continue;
            float* tfar = &RTCRayN_tfar(ray, n, i);
            __m128 t;
            const __m128 found = _mm_and_ps(
                active, Hit4(s, _mm_loadu_ps(&RTCRayN_org_x(ray, n, i)),
                             _mm_loadu_ps(&RTCRayN_org_y(ray, n, i)),
                             _mm_loadu_ps(&RTCRayN_org_z(ray, n, i)),
                             _mm_loadu_ps(&RTCRayN_dir_x(ray, n, i)),
                             _mm_loadu_ps(&RTCRayN_dir_y(ray, n, i)),
                             _mm_loadu_ps(&RTCRayN_dir_z(ray, n, i)),
                             _mm_loadu_ps(&RTCRayN_tnear(ray, n, i)), _mm_loadu_ps(tfar), &t));
            StoreMasked(tfar, found, _mm_set1_ps(-kInf));
        }
        return;
    }
    for (; i < n; ++i) {
        if (args->valid[i] != -1) continue;
        float t;
        if (Hit(s, RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i), RTCRayN_org_z(ray, n, i),
                RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i),
                RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), &t))
            RTCRayN_tfar(ray, n, i) = -kInf;
    }
}

constexpr RTCIntersectFunctionN SphereIntersect =
    UserIntersect<FloatSphere, SphereHit, Sphere4, SphereNormal, SphereNormal4>;
constexpr RTCOccludedFunctionN SphereOccluded = UserOccluded<FloatSphere, SphereHit, Sphere4>;
constexpr RTCIntersectFunctionN ConeIntersect =
    UserIntersect<FloatCone, ConeHit, Cone4, ConeNormal, ConeNormal4>;
constexpr RTCOccludedFunctionN ConeOccluded = UserOccluded<FloatCone, ConeHit, Cone4>;

void SphereBounds(const RTCBoundsFunctionArguments* args) {
    const auto* d = static_cast<const UserData<FloatSphere>*>(args->geometryUserPtr);
    const FloatSphere& s = d->shapes[args->primID];
    // Widened by a few ulps for the roundings of c - r and c + r.
    const float pad = 1e-6f * (std::max({std::fabs(s.x), std::fabs(s.y), std::fabs(s.z)}) + s.r);
    args->bounds_o->lower_x = s.x - s.r - pad;
    args->bounds_o->lower_y = s.y - s.r - pad;
    args->bounds_o->lower_z = s.z - s.r - pad;
    args->bounds_o->upper_x = s.x + s.r + pad;
    args->bounds_o->upper_y = s.y + s.r + pad;
    args->bounds_o->upper_z = s.z + s.r + pad;
}

// The box of the two end discs, as the renderer's ConeBounds: each disc's extent along axis i
// is r sqrt(1 - w_i^2), here r |(w_j, w_k)|, the same for a unit w without the cancellation of
// 1 - w_i^2 when w nearly runs along axis i. Widened by a few ulps, as the sphere's box, for the
// roundings of the apex and of the discs' extents.
void FloatConeBounds(const RTCBoundsFunctionArguments* args) {
    const auto* d = static_cast<const UserData<FloatCone>*>(args->geometryUserPtr);
    const FloatCone& c = d->shapes[args->primID];
    const float w[3] = {c.wx, c.wy, c.wz};
    const float base[3] = {c.x, c.y, c.z};
    // The apex radius can round below 0; the quadric is the same with either sign.
    const float radii[2] = {std::fabs(c.r), std::fabs(c.r + c.slope * c.height)};
    float lower[3], upper[3], magnitude = 0.0f;
    for (int i = 0; i < 3; ++i) {
        const float spread =
            std::sqrt(w[(i + 1) % 3] * w[(i + 1) % 3] + w[(i + 2) % 3] * w[(i + 2) % 3]);
        const float ends[2] = {base[i], base[i] + c.height * w[i]};
        lower[i] = std::min(ends[0] - radii[0] * spread, ends[1] - radii[1] * spread);
        upper[i] = std::max(ends[0] + radii[0] * spread, ends[1] + radii[1] * spread);
        magnitude = std::max({magnitude, std::fabs(lower[i]), std::fabs(upper[i])});
    }
    const float pad = 1e-6f * magnitude;
    args->bounds_o->lower_x = lower[0] - pad;
    args->bounds_o->lower_y = lower[1] - pad;
    args->bounds_o->lower_z = lower[2] - pad;
    args->bounds_o->upper_x = upper[0] + pad;
    args->bounds_o->upper_y = upper[1] + pad;
    args->bounds_o->upper_z = upper[2] + pad;
}

// ---------------------------------------------------------------------------------------------
// The pure scene.

struct PureScene {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    UserData<FloatSphere> spheres;
    UserData<FloatCone> cones;
    std::vector<std::vector<int>> primOf;  // by geomID, then primID: the ShapeSet primitive
    std::vector<bool> included;            // by ShapeSet primitive: in the pure scene
    bool hasUserGeometry = false;          // spheres or cones, whose tests have an SSE variant

    PureScene() = default;
    PureScene(const PureScene&) = delete;
    PureScene& operator=(const PureScene&) = delete;
    ~PureScene() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }

    // The SSE switch of every user geometry's callbacks.
    void SetSimd(bool on) {
        spheres.simd = on;
        cones.simd = on;
    }

    int ShapePrim(unsigned geomID, unsigned primID) const {
        return geomID == RTC_INVALID_GEOMETRY_ID ? -1 : primOf[geomID][primID];
    }

    // The mesh triangles outside groups, copied; returns how many.
    size_t AddMesh(const RenderScene& rs, const TriangleMesh& mesh) {
        std::vector<int> prims;
        std::vector<std::uint32_t> indices;
        for (size_t i = 0; i < mesh.indices.size(); ++i) {
            if (rs.prims[mesh.prim[i]].group >= 0) continue;
            prims.push_back(mesh.prim[i]);
            indices.insert(indices.end(), mesh.indices[i].begin(), mesh.indices[i].end());
        }
        if (prims.empty()) return 0;
        RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                              RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                              mesh.vertices.size()));
        std::memcpy(v, mesh.vertices.data(), mesh.vertices.size() * 3 * sizeof(float));
        auto* idx = static_cast<std::uint32_t*>(
            rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                    3 * sizeof(std::uint32_t), prims.size()));
        std::memcpy(idx, indices.data(), indices.size() * sizeof(std::uint32_t));
        Attach(geom, std::move(prims));
        return indices.size() / 3;
    }

    size_t AddSpheres(const RenderScene& rs) {
        for (size_t i = 0; i < rs.spheres.size(); ++i) {
            if (!Plain(rs.prims[rs.spherePrim[i]])) continue;
            const Sphere& s = rs.spheres[i];
            spheres.shapes.push_back(
                {static_cast<float>(s.center.x), static_cast<float>(s.center.y),
                 static_cast<float>(s.center.z), static_cast<float>(s.radius)});
            spheres.prims.push_back(rs.spherePrim[i]);
        }
        return AddUser(&spheres, &SphereBounds, SphereIntersect, SphereOccluded);
    }

    size_t AddCones(const RenderScene& rs) {
        for (size_t i = 0; i < rs.cones.size(); ++i) {
            if (!Plain(rs.prims[rs.conePrim[i]])) continue;
            const Cone& c = rs.cones[i];
            cones.shapes.push_back({static_cast<float>(c.base.x), static_cast<float>(c.base.y),
                                    static_cast<float>(c.base.z), static_cast<float>(c.w.x),
                                    static_cast<float>(c.w.y), static_cast<float>(c.w.z),
                                    static_cast<float>(c.height), static_cast<float>(c.baseRadius),
                                    static_cast<float>(c.slope)});
            cones.prims.push_back(rs.conePrim[i]);
        }
        return AddUser(&cones, &FloatConeBounds, ConeIntersect, ConeOccluded);
    }

    void Build(const RenderScene& rs) {
        device = rtcNewDevice(nullptr);
        if (!device) {
            std::fprintf(stderr, "cannot create an Embree device\n");
            std::exit(1);
        }
        rtcSetDeviceErrorFunction(
            device,
            [](void*, RTCError code, const char* message) {
                std::fprintf(stderr, "Embree error %d: %s\n", static_cast<int>(code),
                             message ? message : "");
            },
            nullptr);
        scene = rtcNewScene(device);
        const bool robust = EnvOr("SFFTRACE_BENCH_ROBUST", "1") != "0";
        if (robust) {
            rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
            rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
        }
        included.assign(rs.prims.size(), false);
        const size_t polygons = AddMesh(rs, rs.polygonMesh);
        const size_t triangles = AddMesh(rs, rs.triangleMesh);
        const size_t sphereCount = AddSpheres(rs);
        const size_t coneCount = AddCones(rs);
        rtcCommitScene(scene);

        size_t leftOut[8] = {};
        static const char* kKind[8] = {"spheres",   "boxes",  "cones",   "polygons",
                                       "triangles", "glyphs", "patches", "groups"};
        size_t outside = 0;
        for (size_t i = 0; i < rs.prims.size(); ++i) {
            const Prim& p = rs.prims[i];
            if (p.group >= 0) continue;  // in a group: the group stands for it
            if (!included[i]) {
                ++leftOut[static_cast<int>(p.kind)];
                ++outside;
            }
        }
        std::fprintf(stderr,
                     "pure Embree scene (%s): %zu polygon-mesh and %zu triangle-mesh triangles, "
                     "%zu spheres and %zu cones (user geometry, float)",
                     robust ? "RTC_SCENE_FLAG_ROBUST, build quality high" : "Embree's defaults",
                     polygons, triangles, sphereCount, coneCount);
        if (outside == 0) {
            std::fprintf(stderr, "; nothing left out\n");
        } else {
            std::fprintf(stderr, "; left out (kinds the bench does not implement):");
            for (int k = 0; k < 8; ++k)
                if (leftOut[k]) std::fprintf(stderr, " %zu %s", leftOut[k], kKind[k]);
            std::fprintf(stderr, " (a transformed quadric counts under its kind)\n");
        }
    }

  private:
    // Outside groups and untransformed: the quadrics the bench tests in world space.
    static bool Plain(const Prim& p) { return p.group < 0 && p.transform < 0; }

    // A user geometry over data's primitives; returns how many.
    template <class Shape>
    size_t AddUser(UserData<Shape>* data, RTCBoundsFunction bounds, RTCIntersectFunctionN intersect,
                   RTCOccludedFunctionN occluded) {
        if (data->prims.empty()) return 0;
        RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
        rtcSetGeometryUserPrimitiveCount(geom, static_cast<unsigned>(data->prims.size()));
        rtcSetGeometryUserData(geom, data);
        rtcSetGeometryBoundsFunction(geom, bounds, nullptr);
        rtcSetGeometryIntersectFunction(geom, intersect);
        rtcSetGeometryOccludedFunction(geom, occluded);
        Attach(geom, data->prims);
        hasUserGeometry = true;
        return data->prims.size();
    }

    void Attach(RTCGeometry geom, std::vector<int> prims) {
        rtcCommitGeometry(geom);
        const unsigned id = rtcAttachGeometry(scene, geom);
        rtcReleaseGeometry(geom);
        for (int p : prims) included[p] = true;
        if (primOf.size() <= id) primOf.resize(id + 1);
        primOf[id] = std::move(prims);
    }
};

// ---------------------------------------------------------------------------------------------
// The rays.

struct FloatRay {
    float ox, oy, oz, dx, dy, dz;
};
struct FloatShadowRay {
    float ox, oy, oz, dx, dy, dz, tfar;
};

// The renderer's shadow ray from an eye hit towards `light`.
TraceRay ShadowQuery(const RenderScene& render, const TraceRay& eye, const Hit& hit,
                     const Vec3& light, double tMin) {
    const Vec3 p = eye.ray.org + hit.t * eye.ray.dir;
    Vec3 toLight = light - p;
    const double distance = glm::length(toLight);
    toLight /= distance;
    TraceRay shadow =
        SpawnRay(render, hit.prim, p, MeshFaceNormal(render, hit.prim), toLight, false, tMin);
    shadow.tMax = distance;
    return shadow;
}

// Waechter and Binder's float origin offset along n (Ray Tracing Gems ch. 6), its threshold for
// small coordinates taken relative to the point's largest, as the renderer takes it.
void OffsetOrigin(const float p[3], const float n[3], float out[3]) {
    const float magnitude = std::max({std::fabs(p[0]), std::fabs(p[1]), std::fabs(p[2])});
    for (int i = 0; i < 3; ++i) {
        const int step = static_cast<int>(256.0f * n[i]);
        std::int32_t bits;
        std::memcpy(&bits, &p[i], sizeof bits);
        bits += p[i] < 0.0f ? -step : step;
        float moved;
        std::memcpy(&moved, &bits, sizeof moved);
        out[i] = std::fabs(p[i]) <= magnitude / 32.0f ? p[i] + magnitude / 65536.0f * n[i] : moved;
    }
}

// The pure scene's float shadow ray for the renderer's: the origin moved off the surface along
// the hit primitive's normal on the light's side (the pure scene knows no source primitive).
FloatShadowRay PureShadowRay(const RenderScene& render, const TraceRay& shadow, const Hit& hit) {
    Vec3 n = MeshFaceNormal(render, hit.prim);
    if (n == Vec3(0.0))
        n = hit.normal != Vec3(0.0) ? hit.normal
                                    : PrimNormal(render, hit.prim, shadow.ray.org, hit.u, hit.v);
    if (glm::dot(shadow.ray.dir, n) < 0.0) n = -n;
    const float p[3] = {static_cast<float>(shadow.ray.org.x), static_cast<float>(shadow.ray.org.y),
                        static_cast<float>(shadow.ray.org.z)};
    const float nf[3] = {static_cast<float>(n.x), static_cast<float>(n.y), static_cast<float>(n.z)};
    float o[3];
    OffsetOrigin(p, nf, o);
    return {o[0],
            o[1],
            o[2],
            static_cast<float>(shadow.ray.dir.x),
            static_cast<float>(shadow.ray.dir.y),
            static_cast<float>(shadow.ray.dir.z),
            static_cast<float>(shadow.tMax)};
}

// A pure query's answer, for the checks.
struct PureHit {
    unsigned geomID = RTC_INVALID_GEOMETRY_ID, primID = 0;
    float t = 0.0f;
    bool operator==(const PureHit& o) const {
        return geomID == o.geomID &&
               (geomID == RTC_INVALID_GEOMETRY_ID || (primID == o.primID && t == o.t));
    }
};

// The scene, built once for every benchmark as sfftrace builds it, its rays, and the pure
// scene beside it.
struct Fixture {
    Scene scene;
    RenderScene render;
    std::unique_ptr<EmbreeScene> embree;
    std::unique_ptr<CameraModel> camera;
    int size = 0;
    int n = 0;       // corners per row and column: size + 1
    int blocks = 0;  // blocks of kTile corner rows (pure Embree's)
    // The renderer's strips of corner rows [first, second) (render/sampler.cpp): per band of
    // kBandRows pixel rows, its top edge row alone, then its inner rows in strips that end at
    // multiples of kTile.
    std::vector<std::pair<int, int>> strips;
    double tMin = 0.0;  // the renderer's ray threshold: 1e-4 of a pixel's diagonal
    float tnear = 0.0f;
    std::vector<FloatRay> eye;  // n x n, row by row
    std::vector<Ray> eyeRays;   // the same in double, as the renderer's queries take them
    // One shadow ray per renderer eye hit, in the renderer's walk (Walk): those of batch c
    // (up to kBatch corners) are [batchShadows[c], batchShadows[c + 1]), and strip s's batches
    // are [stripBatches[s], stripBatches[s + 1]).
    std::vector<TraceRay> shadow;
    std::vector<FloatShadowRay> pureShadow;
    std::vector<size_t> batchShadows;
    std::vector<size_t> stripBatches;
    PureScene pure;

    static Fixture& Get() {
        static Fixture fixture;
        return fixture;
    }

  private:
    Fixture();
};

// ---------------------------------------------------------------------------------------------
// The renderer's path.

// Traces row y of corner rays, and with `shadows` one shadow ray per hit; returns the rays.
std::uint64_t TraceRow(const Fixture& f, int y, bool shadows, Rng& rng) {
    std::uint64_t rays = 0;
    for (int x = 0; x <= f.size; ++x) {
        TraceRay eye;
        eye.ray = f.camera->RayThrough(x, y, rng);
        eye.tMin = f.tMin;
        Hit hit;
        ++rays;
        if (!f.embree->Intersect(eye, &hit) || !shadows) continue;
        const TraceRay shadow =
            ShadowQuery(f.render, eye, hit, f.render.lights[0].position, f.tMin);
        benchmark::DoNotOptimize(f.embree->Occluded(shadow));
        ++rays;
    }
    return rays;
}

// The whole image in blocks of 4 rows, as the renderer traces its corner rays.
std::uint64_t TraceImage(const Fixture& f, bool shadows) {
    std::atomic<std::uint64_t> total{0};
    const bool withShadows = shadows && !f.render.lights.empty();
    const tbb::blocked_range<int> rows(0, f.size + 1, 4);
    tbb::parallel_for(rows, [&](const tbb::blocked_range<int>& r) {
        f.embree->PrepareThread();
        Rng rng(0);  // a pinhole camera draws nothing from it
        std::uint64_t rays = 0;
        for (int y = r.begin(); y < r.end(); ++y) rays += TraceRow(f, y, withShadows, rng);
        total += rays;
    });
    return total;
}

// Items [0, count) through `item`, in parallel on threads prepared for queries; returns the
// rays.
template <class ItemFn>
std::uint64_t InParallel(const Fixture& f, int count, ItemFn item) {
    std::atomic<std::uint64_t> total{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, count), [&](const tbb::blocked_range<int>& r) {
        f.embree->PrepareThread();
        std::uint64_t rays = 0;
        for (int i = r.begin(); i < r.end(); ++i) rays += item(i);
        total += rays;
    });
    return total;
}

// Every block of kTile corner rows through `block` (pure Embree's queries).
template <class BlockFn>
std::uint64_t ForEachBlock(const Fixture& f, BlockFn block) {
    return InParallel(f, f.blocks, block);
}

// Every strip of the renderer's walk through `strip` (the renderer's coherent queries).
template <class StripFn>
std::uint64_t ForEachStrip(const Fixture& f, StripFn strip) {
    return InParallel(f, static_cast<int>(f.strips.size()), strip);
}

int RowsOf(const Fixture& f, int block, int* y1) {
    *y1 = std::min(f.n, (block + 1) * kTile);
    return block * kTile;
}

// The corners of strip s as a render walks them (render/sampler.cpp, CornerRows): squares of
// kTile x kTile corners from left to right, each row by row; `visit` takes each corner's index.
template <class Visit>
void Walk(const Fixture& f, int s, Visit visit) {
    const auto [y0, y1] = f.strips[s];
    for (int left = 0; left < f.n; left += kTile)
        for (int y = y0; y < y1; ++y)
            for (int x = left; x < std::min(f.n, left + kTile); ++x) visit(size_t(y) * f.n + x);
}

// The shadow rays of strip s: [*begin, *end).
void StripShadows(const Fixture& f, int s, size_t* begin, size_t* end) {
    *begin = f.batchShadows[f.stripBatches[s]];
    *end = f.batchShadows[f.stripBatches[s + 1]];
}

// The renderer's coherent eye query (IntersectCoherent) on each batch of kBatch corners in the
// renderer's walk, on the eye rays made beforehand.
std::uint64_t RendererEyeCoherent(const Fixture& f, Hit* hitsOut, bool* foundOut) {
    return ForEachStrip(f, [&](int s) {
        TraceRay queries[kBatch];
        Hit hits[kBatch];
        bool found[kBatch];
        size_t corner[kBatch];
        int count = 0;
        std::uint64_t rays = 0;
        auto flush = [&]() {
            f.embree->IntersectCoherent(queries, count, hits, found);
            if (hitsOut)
                for (int i = 0; i < count; ++i) {
                    hitsOut[corner[i]] = hits[i];
                    foundOut[corner[i]] = found[i];
                }
            rays += count;
            count = 0;
        };
        Walk(f, s, [&](size_t i) {
            queries[count].ray = f.eyeRays[i];
            queries[count].tMin = f.tMin;
            corner[count] = i;
            if (++count == kBatch) flush();
        });
        if (count > 0) flush();
        return rays;
    });
}

// The renderer's Occluded on each shadow ray, or OccludedCoherent on each batch's.
std::uint64_t RendererShadow(const Fixture& f, bool coherent, bool* blockedOut) {
    return ForEachStrip(f, [&](int s) {
        thread_local std::vector<OcclusionResult> results;
        size_t begin, end;
        StripShadows(f, s, &begin, &end);
        if (!coherent) {
            for (size_t i = begin; i < end; ++i) {
                const bool blocked = f.embree->Occluded(f.shadow[i]);
                if (blockedOut) blockedOut[i] = blocked;
                benchmark::DoNotOptimize(blocked);
            }
            return end - begin;
        }
        for (size_t c = f.stripBatches[s]; c < f.stripBatches[s + 1]; ++c) {
            const size_t first = f.batchShadows[c], count = f.batchShadows[c + 1] - first;
            results.resize(std::max(results.size(), count));
            f.embree->OccludedCoherent(f.shadow.data() + first, static_cast<int>(count),
                                       results.data());
            if (blockedOut)
                for (size_t k = 0; k < count; ++k) blockedOut[first + k] = results[k].blocked;
        }
        return end - begin;
    });
}

// ---------------------------------------------------------------------------------------------
// Pure Embree.

void FillRay(const FloatRay& r, float tnear, unsigned id, RTCRay* out) {
    out->org_x = r.ox;
    out->org_y = r.oy;
    out->org_z = r.oz;
    out->tnear = tnear;
    out->dir_x = r.dx;
    out->dir_y = r.dy;
    out->dir_z = r.dz;
    out->time = 0.0f;
    out->tfar = kInf;
    out->mask = 0xFFFFFFFFu;
    out->id = id;
    out->flags = 0;
}

void FillShadowRay(const FloatShadowRay& r, float tnear, unsigned id, RTCRay* out) {
    FillRay({r.ox, r.oy, r.oz, r.dx, r.dy, r.dz}, tnear, id, out);
    out->tfar = r.tfar;
}

void FillRayHit(const FloatRay& r, float tnear, unsigned id, RTCRayHit* out) {
    FillRay(r, tnear, id, &out->ray);
    out->hit.geomID = RTC_INVALID_GEOMETRY_ID;
    out->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

PureHit HitOf(const RTCRayHit& rh) {
    return {rh.hit.geomID, rh.hit.primID, rh.ray.tfar};
}

RTCIntersectContext Context(bool coherent) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    return ctx;
}

// rtcIntersect1 one ray at a time, or rtcIntersect1M over each row (coherent).
std::uint64_t PureRows(const Fixture& f, bool stream, PureHit* out) {
    return ForEachBlock(f, [&](int b) {
        thread_local std::vector<RTCRayHit> row;
        row.resize(f.n);
        RTCIntersectContext ctx = Context(stream);
        int y1;
        for (int y = RowsOf(f, b, &y1); y < y1; ++y) {
            const FloatRay* rays = f.eye.data() + size_t(y) * f.n;
            if (stream) {
                for (int x = 0; x < f.n; ++x)
                    FillRayHit(rays[x], f.tnear, static_cast<unsigned>(x), &row[x]);
                rtcIntersect1M(f.pure.scene, &ctx, row.data(), static_cast<unsigned>(f.n),
                               sizeof(RTCRayHit));
            } else {
                for (int x = 0; x < f.n; ++x) {
                    FillRayHit(rays[x], f.tnear, 0, &row[x]);
                    rtcIntersect1(f.pure.scene, &ctx, &row[x]);
                }
            }
            if (out)
                for (int x = 0; x < f.n; ++x) out[size_t(y) * f.n + x] = HitOf(row[x]);
        }
        return std::uint64_t(y1 - b * kTile) * f.n;
    });
}

// Lane l of a 16-wide packet: corner (x0 + l % 4, y0 + l / 4); lanes outside the image are
// invalid (and inactive for the stream: tnear > tfar).
void FillPacket(const Fixture& f, int x0, int y0, int* valid, RTCRayHit16* p) {
    for (int l = 0; l < 16; ++l) {
        const int x = x0 + l % kTile, y = y0 + l / kTile;
        const bool inside = x < f.n && y < f.n;
        valid[l] = inside ? -1 : 0;
        const FloatRay r = inside ? f.eye[size_t(y) * f.n + x] : FloatRay{0, 0, 0, 0, 0, 1};
        p->ray.org_x[l] = r.ox;
        p->ray.org_y[l] = r.oy;
        p->ray.org_z[l] = r.oz;
        p->ray.tnear[l] = inside ? f.tnear : kInf;
        p->ray.dir_x[l] = r.dx;
        p->ray.dir_y[l] = r.dy;
        p->ray.dir_z[l] = r.dz;
        p->ray.time[l] = 0.0f;
        p->ray.tfar[l] = inside ? kInf : 0.0f;
        p->ray.mask[l] = 0xFFFFFFFFu;
        p->ray.id[l] = static_cast<unsigned>(l);
        p->ray.flags[l] = 0;
        p->hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
        p->hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
    }
}

void StorePacket(const Fixture& f, int x0, int y0, const RTCRayHit16& p, PureHit* out) {
    for (int l = 0; l < 16; ++l) {
        const int x = x0 + l % kTile, y = y0 + l / kTile;
        if (x < f.n && y < f.n)
            out[size_t(y) * f.n + x] = {p.hit.geomID[l], p.hit.primID[l], p.ray.tfar[l]};
    }
}

// rtcIntersect16 on each 4x4 tile of corners, or rtcIntersectNM (N = 16) on the row of tiles.
std::uint64_t PureTiles(const Fixture& f, bool stream, PureHit* out) {
    return ForEachBlock(f, [&](int b) {
        const int tiles = (f.n + kTile - 1) / kTile, y0 = b * kTile;
        thread_local std::vector<RTCRayHit16> packets;
        packets.resize(tiles);
        alignas(64) int valid[16];
        RTCIntersectContext ctx = Context(true);
        for (int t = 0; t < tiles; ++t) {
            FillPacket(f, t * kTile, y0, valid, &packets[t]);
            if (!stream) rtcIntersect16(valid, f.pure.scene, &ctx, &packets[t]);
        }
        if (stream)
            rtcIntersectNM(f.pure.scene, &ctx, reinterpret_cast<RTCRayHitN*>(packets.data()), 16,
                           static_cast<unsigned>(tiles), sizeof(RTCRayHit16));
        if (out)
            for (int t = 0; t < tiles; ++t) StorePacket(f, t * kTile, y0, packets[t], out);
        return std::uint64_t(std::min(f.n, y0 + kTile) - y0) * f.n;
    });
}

// rtcOccluded1 on each shadow ray, or rtcOccluded1M on each strip's (coherent).
std::uint64_t PureShadow(const Fixture& f, bool stream, bool* blockedOut) {
    return ForEachStrip(f, [&](int s) {
        thread_local std::vector<RTCRay> rays;
        RTCIntersectContext ctx = Context(stream);
        size_t first, end;
        StripShadows(f, s, &first, &end);
        const size_t count = end - first;
        rays.resize(std::max(rays.size(), count));
        if (stream) {
            for (size_t k = 0; k < count; ++k)
                FillShadowRay(f.pureShadow[first + k], f.tnear, static_cast<unsigned>(k), &rays[k]);
            rtcOccluded1M(f.pure.scene, &ctx, rays.data(), static_cast<unsigned>(count),
                          sizeof(RTCRay));
        } else {
            for (size_t k = 0; k < count; ++k) {
                FillShadowRay(f.pureShadow[first + k], f.tnear, 0, &rays[k]);
                rtcOccluded1(f.pure.scene, &ctx, &rays[k]);
            }
        }
        if (blockedOut)
            for (size_t k = 0; k < count; ++k) blockedOut[first + k] = rays[k].tfar < 0.0f;
        return std::uint64_t(count);
    });
}

// ---------------------------------------------------------------------------------------------
// The checks, once at start.

double Percent(size_t part, size_t whole) {
    return whole ? 100.0 * static_cast<double>(part) / static_cast<double>(whole) : 100.0;
}

void CheckSameHits(const PureScene& pure, const char* name, const std::vector<PureHit>& reference,
                   const std::vector<PureHit>& hits) {
    size_t differ = 0, otherT = 0, tie = 0, samePrim = 0;
    double worst = 0.0;
    for (size_t i = 0; i < hits.size(); ++i) {
        const PureHit &a = hits[i], &b = reference[i];
        if (a == b) continue;
        ++differ;
        if (a.geomID == RTC_INVALID_GEOMETRY_ID || b.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        if (a.t == b.t) {
            ++tie;
            samePrim += pure.ShapePrim(a.geomID, a.primID) == pure.ShapePrim(b.geomID, b.primID);
        } else if (a.geomID == b.geomID && a.primID == b.primID) {
            ++otherT;
            worst = std::max(worst, std::fabs(double(a.t) - b.t) / std::fabs(double(b.t)));
        }
    }
    if (!differ) {
        std::fprintf(stderr,
                     "check %-28s %zu eye rays, the same hits as rtcIntersect1 "
                     "(geomID, primID, t)\n",
                     name, hits.size());
        return;
    }
    std::fprintf(stderr,
                 "check %-28s %zu eye rays, %zu DIFFER from rtcIntersect1: %zu another "
                 "Embree primitive at the same t (a tie; %zu of them another triangle of the same "
                 "polygon), %zu the same primitive at another t (largest relative difference "
                 "%.2g), %zu otherwise\n",
                 name, hits.size(), differ, tie, samePrim, otherT, worst, differ - tie - otherT);
}

Fixture::Fixture() {
    const std::string path = EnvOr("SFFTRACE_BENCH_SCENE", SFFTRACE_BENCH_DEFAULT_SCENE);
    size = std::stoi(EnvOr("SFFTRACE_BENCH_SIZE", "1024"));
    n = size + 1;
    blocks = (n + kTile - 1) / kTile;
    Warnings warnings;
    scene = ReadSffFile(path, ReaderOptions{}, &warnings);
    render = BuildRenderScene(scene, BuildOptions{}, &warnings);
    embree = std::make_unique<EmbreeScene>(render);
    camera = std::make_unique<CameraModel>(render.camera, size, size);
    tMin = camera->PixelDistance() * 1e-4;
    tnear = static_cast<float>(tMin);
    std::fprintf(stderr, "scene %s: %zu primitives, %zu lights, %dx%d\n", path.c_str(),
                 render.prims.size(), render.lights.size(), size, size);
    pure.Build(render);

    // The eye rays as the renderer makes them (and hands Embree their floats), the renderer's
    // hits, and from those the shadow rays, in the renderer's walk.
    embree->PrepareThread();
    const size_t count = size_t(n) * n;
    eye.resize(count);
    eyeRays.resize(count);
    std::vector<Hit> rendererHits(count);
    std::vector<char> rendererFound(count);
    Rng rng(0);
    for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
            const size_t i = size_t(y) * n + x;
            TraceRay q;
            q.ray = camera->RayThrough(x, y, rng);
            q.tMin = tMin;
            eyeRays[i] = q.ray;
            eye[i] = {static_cast<float>(q.ray.org.x), static_cast<float>(q.ray.org.y),
                      static_cast<float>(q.ray.org.z), static_cast<float>(q.ray.dir.x),
                      static_cast<float>(q.ray.dir.y), static_cast<float>(q.ray.dir.z)};
            rendererFound[i] = embree->Intersect(q, &rendererHits[i]);
        }
    }
    for (int top = 0; top < n; top += kBandRows) {
        strips.emplace_back(top, top + 1);
        for (int y = top + 1, end = std::min(top + kBandRows, n), next; y < end; y = next) {
            next = std::min((y / kTile + 1) * kTile, end);
            strips.emplace_back(y, next);
        }
    }
    stripBatches.assign(1, 0);
    batchShadows.assign(1, 0);
    for (int strip = 0; strip < static_cast<int>(strips.size()); ++strip) {
        int walked = 0;
        Walk(*this, strip, [&](size_t i) {
            if (rendererFound[i] && !render.lights.empty()) {
                TraceRay q;
                q.ray = eyeRays[i];
                q.tMin = tMin;
                shadow.push_back(
                    ShadowQuery(render, q, rendererHits[i], render.lights[0].position, tMin));
                pureShadow.push_back(PureShadowRay(render, shadow.back(), rendererHits[i]));
            }
            if (++walked % kBatch == 0) batchShadows.push_back(shadow.size());
        });
        if (walked % kBatch != 0) batchShadows.push_back(shadow.size());
        stripBatches.push_back(batchShadows.size() - 1);
    }
    std::fprintf(stderr,
                 "rays: %zu eye rays, %zu shadow rays (from the renderer's eye hits "
                 "towards the first light)\n",
                 count, shadow.size());

    // Pure Embree against itself: every variant the same hits as rtcIntersect1.
    std::vector<PureHit> reference(count), hits(count);
    PureRows(*this, false, reference.data());
    for (const bool simd : {false, true}) {
        if (simd && !pure.hasUserGeometry) break;
        pure.SetSimd(simd);
        const std::string suffix = simd ? " (SSE)" : "";
        PureRows(*this, true, hits.data());
        CheckSameHits(pure, ("rtcIntersect1M" + suffix).c_str(), reference, hits);
        PureTiles(*this, false, hits.data());
        CheckSameHits(pure, ("rtcIntersect16" + suffix).c_str(), reference, hits);
        PureTiles(*this, true, hits.data());
        CheckSameHits(pure, ("rtcIntersectNM" + suffix).c_str(), reference, hits);
    }
    pure.SetSimd(false);
    std::unique_ptr<bool[]> pureBlocked(new bool[shadow.size() + 1]);
    std::unique_ptr<bool[]> blocked(new bool[shadow.size() + 1]);
    PureShadow(*this, false, pureBlocked.get());
    for (const bool simd : {false, true}) {
        if (simd && !pure.hasUserGeometry) break;
        pure.SetSimd(simd);
        PureShadow(*this, true, blocked.get());
        size_t differ = 0;
        for (size_t i = 0; i < shadow.size(); ++i) differ += blocked[i] != pureBlocked[i];
        std::fprintf(stderr, "check %-28s %zu shadow rays, %s\n",
                     simd ? "rtcOccluded1M (SSE)" : "rtcOccluded1M", shadow.size(),
                     differ ? (std::to_string(differ) + " DIFFER from rtcOccluded1").c_str()
                            : "the same answers as rtcOccluded1");
    }
    pure.SetSimd(false);

    // The renderer's coherent path against its one-ray path (the same hits by design).
    {
        std::vector<Hit> coherentHits(count);
        std::unique_ptr<bool[]> coherentFound(new bool[count]);
        RendererEyeCoherent(*this, coherentHits.data(), coherentFound.get());
        size_t differ = 0, tie = 0, otherT = 0;
        for (size_t i = 0; i < count; ++i) {
            const Hit &a = coherentHits[i], &b = rendererHits[i];
            if (coherentFound[i] != bool(rendererFound[i])) {
                ++differ;
            } else if (coherentFound[i] && (a.top != b.top || a.t != b.t)) {
                ++differ;
                // Within the renderer's tie tolerance, where quadrics win ties.
                tie += a.top != b.top && std::fabs(a.t - b.t) <= TieTolerance(b.t);
                otherT += a.top == b.top;
            }
        }
        if (!differ)
            std::fprintf(stderr, "check %-28s %zu eye rays, the same hits as Intersect\n",
                         "renderer IntersectCoherent", count);
        else
            std::fprintf(stderr,
                         "check %-28s %zu eye rays, %zu DIFFER from Intersect: %zu another "
                         "primitive within the tie tolerance, %zu the same primitive at another "
                         "t, %zu otherwise\n",
                         "renderer IntersectCoherent", count, differ, tie, otherT,
                         differ - tie - otherT);
    }

    // The renderer against pure Embree, ray by ray.
    size_t same = 0, bothHit = 0, closeT = 0, onlyRenderer = 0, onlyPure = 0, other = 0,
           notInPure = 0;
    double worst = 0.0;
    for (size_t i = 0; i < count; ++i) {
        const int r = rendererFound[i] ? rendererHits[i].top : -1;
        const int p = pure.ShapePrim(reference[i].geomID, reference[i].primID);
        if (r == p) {
            ++same;
            if (r >= 0) {
                ++bothHit;
                const double rel =
                    std::fabs(reference[i].t - rendererHits[i].t) / std::fabs(rendererHits[i].t);
                worst = std::max(worst, rel);
                closeT += rel <= 1e-5;
            }
            continue;
        }
        if (r >= 0 && !pure.included[r]) ++notInPure;
        if (p < 0)
            ++onlyRenderer;
        else if (r < 0)
            ++onlyPure;
        else
            ++other;
    }
    std::fprintf(stderr,
                 "agreement renderer Intersect / pure rtcIntersect1: %.3f %% of %zu eye rays "
                 "(both miss or the same primitive); differ: %zu hit only by the renderer, %zu "
                 "only by pure Embree, %zu another primitive (%zu of these where the renderer "
                 "hit a primitive left out of the pure scene); t within 1e-5 relative on %.3f "
                 "%% of the common hits (largest difference %.2g)\n",
                 Percent(same, count), count, onlyRenderer, onlyPure, other, notInPure,
                 Percent(closeT, bothHit), worst);
    RendererShadow(*this, false, blocked.get());
    size_t agree = 0, onlyR = 0, byLeftOut = 0, onlyP = 0, bySource = 0;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (size_t i = 0; i < shadow.size(); ++i) {
        if (blocked[i] == pureBlocked[i]) {
            ++agree;
        } else if (blocked[i]) {
            ++onlyR;
            int occluder = -1;
            embree->Occluded(shadow[i], &occluder);
            byLeftOut += occluder >= 0 && !pure.included[occluder];
        } else {
            // What pure Embree met: the primitive the ray leaves, which the renderer skips?
            ++onlyP;
            const FloatShadowRay& r = pureShadow[i];
            RTCRayHit rh;
            FillRayHit({r.ox, r.oy, r.oz, r.dx, r.dy, r.dz}, tnear, 0, &rh);
            rh.ray.tfar = r.tfar;
            rtcIntersect1(pure.scene, &ctx, &rh);
            bySource += pure.ShapePrim(rh.hit.geomID, rh.hit.primID) == shadow[i].source;
        }
    }
    std::fprintf(stderr,
                 "agreement renderer Occluded / pure rtcOccluded1: %.3f %% of %zu shadow rays; "
                 "differ: %zu blocked only for the renderer (%zu of them by a primitive left out "
                 "of the pure scene), %zu only for pure Embree (%zu of them by the primitive the "
                 "ray leaves, which the renderer never meets again: a sphere's or cone's far side "
                 "where the light is behind it)\n",
                 Percent(agree, shadow.size()), shadow.size(), onlyR, byLeftOut, onlyP, bySource);
}

// ---------------------------------------------------------------------------------------------
// The benchmarks.

using ImageFn = std::function<std::uint64_t(Fixture&)>;

void Measure(benchmark::State& state, const ImageFn& image, bool simd) {
    Fixture& f = Fixture::Get();
    f.pure.SetSimd(simd);
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<size_t>(state.range(0)));
    std::uint64_t rays = 0;
    for (auto _ : state) rays += image(f);
    f.pure.SetSimd(false);
    state.counters["rays"] =
        benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
    state.counters["rays_per_image"] =
        static_cast<double>(rays) / static_cast<double>(state.iterations());
}

void Register(const std::string& name, ImageFn image, bool simd = false) {
    const int all = static_cast<int>(std::thread::hardware_concurrency());
    auto* b = benchmark::RegisterBenchmark(
        name.c_str(), [image, simd](benchmark::State& state) { Measure(state, image, simd); });
    b->Arg(1);
    if (all > 1) b->Arg(all);
    b->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
}

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    const Fixture& f = Fixture::Get();  // the checks, before any benchmark runs
    // The renderer's path.
    Register("BM_EyeRays", [](Fixture& g) { return TraceImage(g, false); });
    Register("BM_EyeAndShadowRays", [](Fixture& g) { return TraceImage(g, true); });
    Register("BM_RendererEyeCoherent",
             [](Fixture& g) { return RendererEyeCoherent(g, nullptr, nullptr); });
    Register("BM_RendererShadowRays", [](Fixture& g) { return RendererShadow(g, false, nullptr); });
    Register("BM_RendererShadowCoherent",
             [](Fixture& g) { return RendererShadow(g, true, nullptr); });
    // Pure Embree; rtcIntersect1 and rtcOccluded1 call the user-geometry callbacks with one lane,
    // so only the packet and stream queries have an SSE variant.
    Register("BM_Pure1", [](Fixture& g) { return PureRows(g, false, nullptr); });
    for (const bool simd : {false, true}) {
        if (simd && !f.pure.hasUserGeometry) break;
        const std::string suffix = simd ? "_Sse" : "";
        Register(
            "BM_Pure1M" + suffix, [](Fixture& g) { return PureRows(g, true, nullptr); }, simd);
        Register(
            "BM_Pure16" + suffix, [](Fixture& g) { return PureTiles(g, false, nullptr); }, simd);
        Register(
            "BM_PureNM" + suffix, [](Fixture& g) { return PureTiles(g, true, nullptr); }, simd);
    }
    Register("BM_PureOccluded1", [](Fixture& g) { return PureShadow(g, false, nullptr); });
    for (const bool simd : {false, true}) {
        if (simd && !f.pure.hasUserGeometry) break;
        Register(
            std::string("BM_PureOccluded1M") + (simd ? "_Sse" : ""),
            [](Fixture& g) { return PureShadow(g, true, nullptr); }, simd);
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
