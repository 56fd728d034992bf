#include "geometry/patch_tessellation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "geometry/osd_module.h"
#include "util/module.h"

namespace sfft {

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
    static const SfftOsdApi& api =
        LoadModuleApi<SfftOsdApi>(kSfftOsdModuleName, "sfftrace_osd_api",
                                  "patch tessellation (OpenSubdiv)", kSfftOsdApiVersion);
    return api.tessellate(patches, rate);
}

}  // namespace sfft
