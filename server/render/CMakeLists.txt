# slabcast_render: the Renderer interface and its implementations (float64 reference, GL through EGL
# or OSMesa, the CPU renderer with oneTBB and Google Highway), the list of backends (Backends.hpp),
# the factory that makes one and the probe behind --backend auto (BackendProbe). GL entry points come
# from the backend's GetProcAddress (gl/GlFunctions.hpp), so neither libGL nor libOpenGL is linked:
# only libEGL and libOSMesa.
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(TBB CONFIG REQUIRED)
find_package(hwy CONFIG REQUIRED)

add_library(slabcast_render STATIC
  BackendProbe.cpp
  HeapTuning.cpp
  ReferenceRenderer.cpp
  RenderChecks.cpp
  QualitySetting.cpp
  RendererFactory.cpp
  WindowMap.cpp
  cpu/CpuRenderer.cpp
  cpu/RayCastKernel.cpp
  # The kernel's Highway parts, compiled once per target through RayCastKernel.cpp; private to the
  # library (slabcast_export_headers exports *.hpp only).
  cpu/kernel/Accumulate-inl.h
  cpu/kernel/CastContext-inl.h
  cpu/kernel/CastRows-inl.h
  cpu/kernel/ChunkFootprint-inl.h
  cpu/kernel/ChunkPath-inl.h
  cpu/kernel/RaySetup-inl.h
  cpu/kernel/RowPath-inl.h
  cpu/kernel/VolumeSample-inl.h
  cpu/kernel/WindowCull-inl.h
  cpu/Refinement.cpp
  cpu/CellRowInterpolation.cpp
  cpu/SliceKnots.cpp
  cpu/TileExtremes.cpp
  gl/EglContext.cpp
  gl/GlFunctions.cpp
  gl/GlProgram.cpp
  gl/GlRenderer.cpp
  gl/GlBrickBounds.cpp
  gl/OsMesaContext.cpp
  gl/PinDriversForLeakCheck.cpp
  gl/SlabScreenRect.cpp)
add_library(slabcast::render ALIAS slabcast_render)
# The window loop is worth vectorizing at -O2 too (GCC's default "very cheap" model declines it).
set_source_files_properties(WindowMap.cpp PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-fvect-cost-model=dynamic>")
# A refined render's image-side loops (its cells' decisions, their rows' interpolation in y) are
# worth vectorizing at -O2 too, as the window loop is.
set_source_files_properties(cpu/Refinement.cpp PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-fvect-cost-model=dynamic>")
# A refined render windows its cast pixels in the cell interpolation's loop: bit for bit as
# WindowMap.cpp does, so its products must not be contracted into FMAs (CellRowInterpolation.hpp).
set_source_files_properties(cpu/CellRowInterpolation.cpp PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>")
# The folder's private headers, for both of its libraries (slabcast_render, slabcast_quality).
set(render_private_headers HeapTuning.hpp RenderChecks.hpp cpu/TbbHandOver.hpp gl/PinDriversForLeakCheck.hpp)
slabcast_export_headers(slabcast_render render PRIVATE ${render_private_headers})
target_link_libraries(slabcast_render
  PUBLIC slabcast::proto slabcast::payload slabcast::volume Threads::Threads
  PRIVATE PkgConfig::EGL PkgConfig::OSMESA TBB::tbb hwy::hwy slabcast::shaders slabcast_warnings)

# slabcast_quality: how far an image is from a reference, in display counts (ImageError): the one
# measurement slabcast-bench's quality table and the server's calibration of its interactive
# settings share. Its own library so that the renderers do not link OpenImageIO for it.
add_library(slabcast_quality STATIC ImageError.cpp)
add_library(slabcast::quality ALIAS slabcast_quality)
slabcast_export_headers(slabcast_quality render PRIVATE ${render_private_headers})
target_link_libraries(slabcast_quality
  PUBLIC slabcast::render slabcast::proto
  PRIVATE slabcast::oiio slabcast_warnings)
