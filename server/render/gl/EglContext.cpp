#include "render/gl/EglContext.hpp"

#include <EGL/eglext.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <mutex>
#include <vector>

#include "render/gl/PinDriversForLeakCheck.hpp"

namespace slabcast::render::gl {

using proto::ErrorCode;
using proto::makeError;

std::string eglErrorName(EGLint code) {
    switch (code) {
        case EGL_SUCCESS:
            return "EGL_SUCCESS";
        case EGL_NOT_INITIALIZED:
            return "EGL_NOT_INITIALIZED";
        case EGL_BAD_ACCESS:
            return "EGL_BAD_ACCESS";
        case EGL_BAD_ALLOC:
            return "EGL_BAD_ALLOC";
        case EGL_BAD_ATTRIBUTE:
            return "EGL_BAD_ATTRIBUTE";
        case EGL_BAD_CONFIG:
            return "EGL_BAD_CONFIG";
        case EGL_BAD_CONTEXT:
            return "EGL_BAD_CONTEXT";
        case EGL_BAD_CURRENT_SURFACE:
            return "EGL_BAD_CURRENT_SURFACE";
        case EGL_BAD_DISPLAY:
            return "EGL_BAD_DISPLAY";
        case EGL_BAD_MATCH:
            return "EGL_BAD_MATCH";
        case EGL_BAD_NATIVE_PIXMAP:
            return "EGL_BAD_NATIVE_PIXMAP";
        case EGL_BAD_NATIVE_WINDOW:
            return "EGL_BAD_NATIVE_WINDOW";
        case EGL_BAD_PARAMETER:
            return "EGL_BAD_PARAMETER";
        case EGL_BAD_SURFACE:
            return "EGL_BAD_SURFACE";
        case EGL_CONTEXT_LOST:
            return "EGL_CONTEXT_LOST";
        default: {
            char buf[32];
            std::snprintf(buf, sizeof buf, "EGL error 0x%04X", static_cast<unsigned>(code));
            return buf;
        }
    }
}

namespace {

proto::Error eglFailure(const std::string& call) {
    return makeError(ErrorCode::BackendError, call + ": " + eglErrorName(eglGetError()));
}

bool hasExtension(const char* list, const std::string& name) {
    if (!list) {
        return false;
    }
    const std::string all = std::string(" ") + list + " ";
    return all.find(" " + name + " ") != std::string::npos;
}

// An EGLDisplay is one per (platform, native display) in a process, and eglTerminate ends it for
// every user, so two renderers on one display must not terminate it under each other: count them.
std::mutex gDisplayMutex;
std::map<EGLDisplay, int> gDisplayUsers;

void retainDisplay(EGLDisplay d) {
    std::lock_guard lock(gDisplayMutex);
    ++gDisplayUsers[d];
}

void releaseDisplay(EGLDisplay d) {
    std::lock_guard lock(gDisplayMutex);
    if (--gDisplayUsers[d] <= 0) {
        gDisplayUsers.erase(d);
        eglTerminate(d);
    }
}

// eglQueryDevicesEXT's list; the error says why there is none.
proto::Result<std::vector<EGLDeviceEXT>> queryDevices(const char* clientExtensions) {
    auto query = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    if (!query || (!hasExtension(clientExtensions, "EGL_EXT_device_enumeration") &&
                   !hasExtension(clientExtensions, "EGL_EXT_device_base"))) {
        return makeError(ErrorCode::BackendError, "EGL_EXT_device_enumeration not supported");
    }
    EGLint count = 0;
    if (!query(0, nullptr, &count)) {
        return eglFailure("eglQueryDevicesEXT");
    }
    std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(std::max(count, 0)));
    if (count > 0 && !query(count, devices.data(), &count)) {
        return eglFailure("eglQueryDevicesEXT");
    }
    devices.resize(static_cast<std::size_t>(std::max(count, 0)));
    return devices;
}

}  // namespace

proto::Result<std::vector<EglDeviceInfo>> listEglDevices() {
    const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    auto devices = queryDevices(clientExtensions);
    if (!devices) {
        return devices.error();
    }
    auto queryString =
        reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    std::vector<EglDeviceInfo> out;
    for (std::size_t i = 0; i < devices->size(); ++i) {
        EglDeviceInfo info;
        info.index = static_cast<int>(i);
        const EGLDeviceEXT device = (*devices)[i];
        const char* extensions = queryString ? queryString(device, EGL_EXTENSIONS) : nullptr;
        info.software = hasExtension(extensions, "EGL_MESA_device_software");
        // The most telling name the driver offers: its renderer (EGL_EXT_device_query_name), its DRM
        // node (EGL_EXT_device_drm), else what it is.
        const char* name = nullptr;
        if (queryString && hasExtension(extensions, "EGL_EXT_device_query_name")) {
            name = queryString(device, EGL_RENDERER_EXT);
        }
        if (!name && queryString && hasExtension(extensions, "EGL_EXT_device_drm")) {
            name = queryString(device, EGL_DRM_DEVICE_FILE_EXT);
        }
        info.name = name ? name : info.software ? "EGL_MESA_device_software" : "EGL device";
        out.push_back(std::move(info));
    }
    return out;
}

proto::Result<std::unique_ptr<EglContext>> EglContext::createOnDisplay(EGLDisplay display,
                                                                       std::string description) {
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) {
        return eglFailure("eglInitialize");
    }
    pinLoadedLibrariesForLeakCheck();  // ASan builds only: the leak check at exit reads Mesa's stacks
    retainDisplay(display);
    // From here the context owns the display reference, so every early return releases it.
    std::unique_ptr<EglContext> ctx(new EglContext());
    ctx->mDisplay = display;
    ctx->mDescription = std::move(description);

    if (!hasExtension(eglQueryString(display, EGL_EXTENSIONS), "EGL_KHR_surfaceless_context")) {
        return makeError(ErrorCode::BackendError,
                         "eglQueryString: EGL_KHR_surfaceless_context not supported");
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
        return eglFailure("eglBindAPI(EGL_OPENGL_API)");
    }
    // No surface is ever made, so any config that renders desktop GL will do; pbuffer configs are the
    // ones every windowless platform offers.
    const EGLint configAttribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                    EGL_NONE};
    EGLConfig config = nullptr;
    EGLint configs = 0;
    if (!eglChooseConfig(display, configAttribs, &config, 1, &configs)) {
        return eglFailure("eglChooseConfig");
    }
    if (configs < 1) {
        if (!hasExtension(eglQueryString(display, EGL_EXTENSIONS), "EGL_KHR_no_config_context")) {
            return makeError(ErrorCode::BackendError, "eglChooseConfig: no desktop GL config");
        }
        config = EGL_NO_CONFIG_KHR;
    }
    const EGLint contextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                     3,
                                     EGL_CONTEXT_MINOR_VERSION,
                                     3,
                                     EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                     EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                     EGL_NONE};
    ctx->mContext = eglCreateContext(display, config, EGL_NO_CONTEXT, contextAttribs);
    if (ctx->mContext == EGL_NO_CONTEXT) {
        return eglFailure("eglCreateContext(GL 3.3 core)");
    }
    if (auto r = ctx->makeCurrent(); !r) {
        return r.error();
    }
    return ctx;
}

proto::Result<std::unique_ptr<EglContext>> EglContext::create(EglPlatform platform, int device) {
    const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    auto getPlatformDisplay =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!getPlatformDisplay || !hasExtension(clientExtensions, "EGL_EXT_platform_base")) {
        return makeError(ErrorCode::BackendError, "eglGetProcAddress: EGL_EXT_platform_base not supported");
    }
    std::string failures;
    auto note = [&](const std::string& what) { failures += (failures.empty() ? "" : "; ") + what; };

    if (platform != EglPlatform::Surfaceless || device >= 0) {
        auto devices = hasExtension(clientExtensions, "EGL_EXT_platform_device")
                           ? queryDevices(clientExtensions)
                           : proto::Result<std::vector<EGLDeviceEXT>>(
                                 makeError(ErrorCode::BackendError, "EGL_EXT_platform_device not supported"));
        const auto count = devices ? static_cast<int>(devices->size()) : 0;
        if (!devices) {
            note(devices.error().message);
        } else if (count == 0) {
            note("eglQueryDevicesEXT: no EGL devices");
        } else if (device >= count) {
            note("EGL device " + std::to_string(device) + " asked for, but there are " +
                 std::to_string(count));
        }
        for (int i = device >= 0 ? device : 0; i < (device >= 0 ? std::min(device + 1, count) : count); ++i) {
            EGLDisplay d =
                getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, (*devices)[static_cast<std::size_t>(i)], nullptr);
            if (d == EGL_NO_DISPLAY) {
                note(eglFailure("eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT)").message);
                continue;
            }
            auto ctx = createOnDisplay(d, "EGL device " + std::to_string(i) + " of " + std::to_string(count) +
                                              " (EGL_EXT_platform_device)");
            if (ctx) {
                return ctx;
            }
            note("device " + std::to_string(i) + ": " + ctx.error().message);
        }
        if (device >= 0) {
            return makeError(ErrorCode::BackendError, "EGL: no usable context (" + failures + ")");
        }
    }
    if (platform != EglPlatform::Device) {
        if (!hasExtension(clientExtensions, "EGL_MESA_platform_surfaceless")) {
            note("EGL_MESA_platform_surfaceless not supported");
        } else {
            EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
            if (d == EGL_NO_DISPLAY) {
                note(eglFailure("eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA)").message);
            } else {
                auto ctx = createOnDisplay(d, "EGL surfaceless (EGL_MESA_platform_surfaceless)");
                if (ctx) {
                    return ctx;
                }
                note("surfaceless: " + ctx.error().message);
            }
        }
    }
    return makeError(ErrorCode::BackendError, "EGL: no usable context (" + failures + ")");
}

EglContext::~EglContext() {
    if (mDisplay == EGL_NO_DISPLAY) {
        return;
    }
    if (mContext != EGL_NO_CONTEXT) {
        if (eglGetCurrentContext() == mContext) {
            eglMakeCurrent(mDisplay, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        }
        eglDestroyContext(mDisplay, mContext);
    }
    releaseDisplay(mDisplay);
}

proto::Result<void> EglContext::makeCurrent() {
    // The API is per thread: bind it again in case another renderer on this thread changed it.
    if (!eglBindAPI(EGL_OPENGL_API)) {
        return eglFailure("eglBindAPI(EGL_OPENGL_API)");
    }
    if (!eglMakeCurrent(mDisplay, EGL_NO_SURFACE, EGL_NO_SURFACE, mContext)) {
        return eglFailure("eglMakeCurrent");
    }
    return {};
}

GlProc EglContext::getProcAddress(const char* name) const {
    return eglGetProcAddress(name);
}

}  // namespace slabcast::render::gl
