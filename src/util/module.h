// Loadable modules of sfftrace (libsfftrace_oiio, libsfftrace_osd): libraries that are costly to
// load and that most renders never need stay out of the executable and are opened on first use.
#pragma once

#include <functional>
#include <string>

namespace sfft {

// The entry point `symbol` of the module file `name`, looked for beside the executable, in the
// install layout's lib/sfftrace, in the build tree, then on the dynamic linker's search path:
// the first candidate that loads, exports the symbol and is accepted (accept(entry), e.g. its
// interface version matches). Throws InputError naming `purpose` and every candidate's failure.
void* LoadModuleEntry(const char* name, const char* symbol, const std::string& purpose,
                      const std::function<bool(void* entry)>& accept);

// A module's interface: the Api struct (its first member `int version`) that its entry point
// `symbol`, a function of no arguments, returns, from the first candidate whose version is
// `version`.
template <class Api>
const Api& LoadModuleApi(const char* name, const char* symbol, const std::string& purpose,
                         int version) {
    const Api* api = nullptr;
    LoadModuleEntry(name, symbol, purpose, [&](void* entry) {
        api = reinterpret_cast<const Api* (*)()>(entry)();
        return api && api->version == version;
    });
    return *api;
}

}  // namespace sfft
