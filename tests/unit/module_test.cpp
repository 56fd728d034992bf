#include "util/module.h"

#include <gtest/gtest.h>

#include <string>

#include "geometry/osd_module.h"
#include "util/error.h"

namespace sfft {
namespace {

// The message names what needed the module and why each place it looked failed.
std::string LoadFailure(const char* name, const char* symbol, bool accepted) {
    try {
        LoadModuleEntry(name, symbol, "this test", [&](void*) { return accepted; });
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

TEST(Module, LoadsTheBuildsOwnModule) {
    void* entry = LoadModuleEntry(kSfftOsdModuleName, "sfftrace_osd_api", "this test",
                                  [](void*) { return true; });
    ASSERT_NE(entry, nullptr);
    const SfftOsdApi& api = LoadModuleApi<SfftOsdApi>(kSfftOsdModuleName, "sfftrace_osd_api",
                                                      "this test", kSfftOsdApiVersion);
    EXPECT_EQ(api.version, kSfftOsdApiVersion);
    EXPECT_EQ(&api, reinterpret_cast<const SfftOsdApi* (*)()>(entry)());
    // Another build's interface version is refused.
    EXPECT_THROW(LoadModuleApi<SfftOsdApi>(kSfftOsdModuleName, "sfftrace_osd_api", "this test",
                                           kSfftOsdApiVersion + 1),
                 InputError);
}

TEST(Module, SaysWhyAModuleDidNotLoad) {
    const std::string missing = LoadFailure("libsfftrace_no_such_module.so", "entry", true);
    EXPECT_NE(missing.find("this test needs the module libsfftrace_no_such_module.so"),
              std::string::npos)
        << missing;
    EXPECT_NE(missing.find("cannot open shared object file"), std::string::npos) << missing;
    // Found, but its symbol is missing or its version refused.
    EXPECT_NE(
        LoadFailure(kSfftOsdModuleName, "no_such_symbol", true).find("is not this build's module"),
        std::string::npos);
    EXPECT_NE(LoadFailure(kSfftOsdModuleName, "sfftrace_osd_api", false)
                  .find("is not this build's module"),
              std::string::npos);
}

}  // namespace
}  // namespace sfft
