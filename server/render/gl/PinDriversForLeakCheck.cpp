#include "render/gl/PinDriversForLeakCheck.hpp"

#if defined(__SANITIZE_ADDRESS__)
#include <dlfcn.h>
#include <link.h>

#include <mutex>
#include <string>
#include <vector>
#endif

namespace slabcast::render::gl {

#if defined(__SANITIZE_ADDRESS__)
namespace {

int collectName(dl_phdr_info* info, std::size_t, void* names) {
    if (info->dlpi_name && info->dlpi_name[0] != '\0') {
        static_cast<std::vector<std::string>*>(names)->emplace_back(info->dlpi_name);
    }
    return 0;
}

}  // namespace

void pinLoadedLibrariesForLeakCheck() {
    static std::mutex mutex;
    static std::size_t pinned = 0;  // libraries are pinned in load order; a later call pins the new ones
    std::lock_guard lock(mutex);
    std::vector<std::string> names;
    dl_iterate_phdr(collectName, &names);  // dlopen is not called from inside: it holds the loader's lock
    for (std::size_t i = pinned; i < names.size(); ++i) {
        // RTLD_NOLOAD: only libraries already loaded; RTLD_NODELETE: never unmapped. The handle's
        // reference is kept on purpose.
        dlopen(names[i].c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
    }
    pinned = names.size();
}
#else
void pinLoadedLibrariesForLeakCheck() {}
#endif

}  // namespace slabcast::render::gl
