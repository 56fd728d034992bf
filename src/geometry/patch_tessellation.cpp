#include "geometry/patch_tessellation.h"

#include <opensubdiv/bfr/refinerSurfaceFactory.h>
#include <opensubdiv/bfr/surface.h>
#include <opensubdiv/bfr/tessellation.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace sfft {

namespace {

namespace osd = OpenSubdiv;

// Uniform cubic B-spline points with the same curve as Bezier points b: the inverse of
// b0 = (c0 + 4 c1 + c2) / 6, b1 = (2 c1 + c2) / 3, b2 = (c1 + 2 c2) / 3, b3 = (c1 + 4 c2 + c3) / 6.
constexpr double kBezierToBSpline[4][4] = {
    {6, -7, 2, 0}, {0, 2, -1, 0}, {0, -1, 2, 0}, {0, 2, -7, 6}};

// The 4 x 4 cage, row-major like the net, as flat coordinates for Bfr.
std::array<double, 48> BSplineCage(const Patch& p) {
    std::array<Vec3, 16> rows{};
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i)
            for (int k = 0; k < 4; ++k)
                rows[4 * j + i] += kBezierToBSpline[i][k] * p.net[4 * j + k];
    std::array<double, 48> cage{};
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
            Vec3 c(0.0);
            for (int k = 0; k < 4; ++k) c += kBezierToBSpline[j][k] * rows[4 * k + i];
            for (int a = 0; a < 3; ++a) cage[3 * (4 * j + i) + a] = c[a];
        }
    }
    return cage;
}

// The topology of one cage, 9 quads on a 4 x 4 grid of points. Its centre face has only
// regular valence-4 vertices around it, so its limit surface is the bicubic B-spline patch.
std::unique_ptr<osd::Far::TopologyRefiner> CageRefiner() {
    using Factory = osd::Far::TopologyRefinerFactory<osd::Far::TopologyDescriptor>;
    std::array<int, 9> sizes;
    sizes.fill(4);
    std::array<int, 36> indices;
    for (int f = 0; f < 9; ++f) {
        const int g = 4 * (f / 3) + f % 3;  // the face's first corner, counter-clockwise
        const int corners[4] = {g, g + 1, g + 5, g + 4};
        std::copy(corners, corners + 4, &indices[4 * f]);
    }
    osd::Far::TopologyDescriptor desc;
    desc.numVertices = 16;
    desc.numFaces = 9;
    desc.numVertsPerFace = sizes.data();
    desc.vertIndicesPerFace = indices.data();
    osd::Sdc::Options sdc;
    sdc.SetVtxBoundaryInterpolation(osd::Sdc::Options::VTX_BOUNDARY_EDGE_ONLY);
    return std::unique_ptr<osd::Far::TopologyRefiner>(
        Factory::Create(desc, Factory::Options(osd::Sdc::SCHEME_CATMARK, sdc)));
}

constexpr int kCentreFace = 4;  // its corners are points 5, 6, 10, 9: u runs along the rows

}  // namespace

double PatchTessellationErrorBound(const Patch& p, int rate) {
    // |S_uu| <= 6 max |second u difference|, |S_uv| <= 9 max |mixed difference|, likewise S_vv.
    const std::array<Vec3, 16>& n = p.net;
    double uu = 0.0, uv = 0.0, vv = 0.0;
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
            const int k = 4 * j + i;
            if (i < 2) uu = std::max(uu, glm::length(n[k + 2] - 2.0 * n[k + 1] + n[k]));
            if (j < 2) vv = std::max(vv, glm::length(n[k + 8] - 2.0 * n[k + 4] + n[k]));
            if (i < 3 && j < 3)
                uv = std::max(uv, glm::length(n[k + 5] - n[k + 4] - n[k + 1] + n[k]));
        }
    }
    const double h = 1.0 / rate;
    return h * h / 8.0 * (6.0 * uu + 2.0 * 9.0 * uv + 6.0 * vv);
}

int AutoRate(const std::vector<Patch>& patches, double maxChordError) {
    int rate = 1;
    for (const Patch& p : patches) {
        // The bound falls off as 1 / rate^2.
        const double needed =
            std::ceil(std::sqrt(PatchTessellationErrorBound(p, 1) / maxChordError));
        rate = std::max(rate, static_cast<int>(std::min<double>(needed, kMaxPatchRate)));
    }
    return rate;
}

PatchMesh TessellatePatches(const std::vector<Patch>& patches, int rate) {
    if (rate < 1 || rate > kMaxPatchRate)
        throw std::invalid_argument("patch tessellation rate out of range");
    // Every cage has the same topology, so one surface and one tessellation serve all patches.
    const std::unique_ptr<osd::Far::TopologyRefiner> refiner = CageRefiner();
    osd::Bfr::RefinerSurfaceFactory<> factory(*refiner);
    osd::Bfr::Surface<double> surface;
    if (!factory.InitVertexSurface(kCentreFace, &surface) || !surface.IsRegular())
        throw std::logic_error("patch cage has no regular centre face");
    const osd::Bfr::Tessellation tess(surface.GetParameterization(), rate,
                                      osd::Bfr::Tessellation::Options().SetFacetSize(3));
    std::vector<double> coords(2 * tess.GetNumCoords());
    tess.GetCoords(coords.data());
    // The pattern's coordinates are multiples of 1/rate; computing them one way keeps shared
    // boundaries identical (1 - 1/3 and 2/3 differ in the last bit).
    for (double& c : coords) c = std::round(c * rate) / rate;
    std::vector<int> facets(3 * tess.GetNumFacets());
    tess.GetFacets(facets.data());

    const osd::Bfr::Surface<double>::PointDescriptor xyz(3);
    std::vector<double> patchPoints(3 * surface.GetNumPatchPoints());
    PatchMesh mesh;
    for (size_t k = 0; k < patches.size(); ++k) {
        const std::array<double, 48> cage = BSplineCage(patches[k]);
        surface.PreparePatchPoints(cage.data(), xyz, patchPoints.data(), xyz);
        const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
        for (int c = 0; c < tess.GetNumCoords(); ++c) {
            const double* uv = &coords[2 * c];
            double p[3], du[3], dv[3];
            surface.Evaluate(uv, patchPoints.data(), xyz, p, du, dv);
            const bool boundary = c < tess.GetNumBoundaryCoords();
            mesh.positions.push_back(boundary ? PatchPoint(patches[k], uv[0], uv[1])
                                              : Vec3(p[0], p[1], p[2]));
            mesh.normals.push_back(PatchNormalFromPartials(
                patches[k], uv[0], uv[1], Vec3(du[0], du[1], du[2]), Vec3(dv[0], dv[1], dv[2])));
            mesh.uv.emplace_back(uv[0], uv[1]);
        }
        for (size_t f = 0; f < facets.size(); f += 3) {
            mesh.triangles.push_back(
                {base + facets[f], base + facets[f + 1], base + facets[f + 2]});
            mesh.trianglePatch.push_back(static_cast<uint32_t>(k));
        }
    }
    return mesh;
}

}  // namespace sfft
