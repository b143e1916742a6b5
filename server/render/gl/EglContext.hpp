#pragma once
// A GL 3.3 core context through EGL with no surface (EGL_KHR_surfaceless_context): on a GPU through
// EGL_EXT_platform_device (eglQueryDevicesEXT; how NVIDIA's driver is reached without X), otherwise
// through EGL_MESA_platform_surfaceless (Mesa's llvmpipe when there is no GPU). Debian's libEGL is
// glvnd, which only offers these platforms through eglGetPlatformDisplayEXT. One thread creates,
// uses and destroys it.

#include <memory>
#include <string>
#include <vector>

#include <EGL/egl.h>

#include "render/gl/GlContext.hpp"

namespace slabcast::render::gl {

// An EGL device as eglQueryDevicesEXT lists it (EGL_EXT_device_enumeration).
struct EglDeviceInfo {
    int index = 0;
    std::string name;       // the renderer or DRM device it names, e.g. "NVIDIA H100", "/dev/dri/renderD128"
    bool software = false;  // EGL_MESA_device_software (Mesa's llvmpipe): no GPU behind it
};

// Every EGL device, in eglQueryDevicesEXT's order (the index is what EglContext::create takes), or why
// none can be listed. Loads nothing else; any thread.
proto::Result<std::vector<EglDeviceInfo>> listEglDevices();

enum class EglPlatform {
    Any,          // device platform first, then surfaceless
    Device,       // EGL_EXT_platform_device only
    Surfaceless,  // EGL_MESA_platform_surfaceless only
};

class EglContext final : public GlContext {
  public:
    // Creates and makes current a context; errors name the EGL call and its code for each platform
    // tried, e.g. "eglInitialize: EGL_NOT_INITIALIZED". device >= 0: only that EGL device (an index of
    // listEglDevices), on the device platform; -1: the first device that works, then (platform Any)
    // surfaceless.
    static proto::Result<std::unique_ptr<EglContext>> create(EglPlatform platform = EglPlatform::Any,
                                                             int device = -1);
    ~EglContext() override;
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

    std::string apiName() const override { return "egl"; }
    std::string description() const override { return mDescription; }
    proto::Result<void> makeCurrent() override;
    GlProc getProcAddress(const char* name) const override;

  private:
    EglContext() = default;
    static proto::Result<std::unique_ptr<EglContext>> createOnDisplay(EGLDisplay display,
                                                                      std::string description);

    EGLDisplay mDisplay = EGL_NO_DISPLAY;
    EGLContext mContext = EGL_NO_CONTEXT;
    std::string mDescription;
};

// "EGL_BAD_ALLOC" etc. for an eglGetError code.
std::string eglErrorName(EGLint code);

}  // namespace slabcast::render::gl
