// libsfftrace_osd: patches tessellated through OpenSubdiv's Bfr, behind osd_module.h (see there
// for why it is a module). Each patch becomes the uniform bicubic B-spline cage whose limit
// surface is exactly the patch.
#include "geometry/osd_module.h"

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

PatchMesh Tessellate(const std::vector<Patch>& patches, int rate) {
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

const SfftOsdApi kApi = {kSfftOsdApiVersion, Tessellate};

}  // namespace

}  // namespace sfft

extern "C" __attribute__((visibility("default"))) const SfftOsdApi* sfftrace_osd_api(void) {
    return &sfft::kApi;
}
