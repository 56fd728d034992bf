#include "util/module.h"

#include <dlfcn.h>

#include <algorithm>
#include <filesystem>

#include "util/error.h"

namespace sfft {

void* LoadModuleEntry(const char* name, const char* symbol, const std::string& purpose,
                      const std::function<bool(void* entry)>& accept) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path exeDir = fs::read_symlink("/proc/self/exe", ec).parent_path();
    // The build directory's module serves only executables of the build tree: an installed
    // or packaged sfftrace must load its own, or say that it cannot.
    const fs::path buildTree = fs::weakly_canonical(SFFTRACE_BUILD_TREE, ec);
    const auto [mismatch, rest] =
        std::mismatch(buildTree.begin(), buildTree.end(), exeDir.begin(), exeDir.end());
    const bool inBuildTree = !buildTree.empty() && mismatch == buildTree.end();
    std::string reasons;
    for (const fs::path& candidate : {exeDir / name, exeDir / ".." / "lib" / "sfftrace" / name,
                                      fs::path(SFFTRACE_MODULE_BUILD_DIR) / name, fs::path(name)}) {
        if (candidate.has_parent_path() && !fs::exists(candidate, ec)) continue;
        if (!inBuildTree && candidate.parent_path() == SFFTRACE_MODULE_BUILD_DIR) continue;
        void* handle = dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            reasons += std::string("; ") + dlerror();
            continue;
        }
        void* entry = dlsym(handle, symbol);
        if (entry && accept(entry)) return entry;
        reasons += "; " + candidate.string() + " is not this build's module";
    }
    throw InputError(purpose + " needs the module " + name + ", which did not load" + reasons);
}

}  // namespace sfft
