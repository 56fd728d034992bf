// The interface of libsfftrace_osd, the loadable module that holds every OpenSubdiv call.
// OpenSubdiv and the OpenMP runtime it pulls in would cost every process their loading, and
// only renders that tessellate patches use them, so sfftrace loads the module on first use
// (util/module.h; docs/performance.md has the cost). Module and executable come from one
// build, so the interface passes C++ types.
#pragma once

#include <vector>

#include "geometry/patch_tessellation.h"

extern "C" {

struct SfftOsdApi {
    int version;  // kSfftOsdApiVersion of the module's build
    // TessellatePatches' work, for a rate already checked to lie in [1, kMaxPatchRate].
    sfft::PatchMesh (*tessellate)(const std::vector<sfft::Patch>& patches, int rate);
};

// The module's one exported symbol.
const SfftOsdApi* sfftrace_osd_api(void);
}

constexpr int kSfftOsdApiVersion = 1;
constexpr const char* kSfftOsdModuleName = "libsfftrace_osd.so";
