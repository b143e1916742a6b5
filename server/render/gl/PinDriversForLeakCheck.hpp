#pragma once
// Under AddressSanitizer only: keeps every shared library loaded now (Mesa's DRI driver, LLVM, the
// EGL vendor library) loaded until the process ends.
//
// Why: LeakSanitizer checks for leaks at exit, after Mesa's loader has dlclosed its driver at
// eglTerminate. A block that the driver allocated and still holds is then reported with a stack
// into a module that is no longer mapped ("<unknown module>"), so no suppression in
// tests/ci/lsan.supp can name it and the report cannot be read. Pinned, the driver is still mapped
// at the check: its frames name their library and the library's suppression applies. Outside ASan
// builds this does nothing, so the product unloads its drivers as before.

namespace slabcast::render::gl {

// Call after eglInitialize has loaded the driver. Any thread; cheap after the first call.
void pinLoadedLibrariesForLeakCheck();

}  // namespace slabcast::render::gl
