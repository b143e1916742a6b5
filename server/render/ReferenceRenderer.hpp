#pragma once
// The float64 reference renderer: the oracle every other renderer is tested against. It evaluates
// proto/GEOMETRY.md literally (per pixel, per plane, double precision, no caches, no shortcuts beyond
// skipping planes that cannot meet the volume), so it is slow and meant for tests and the CLI's
// --backend reference. Rows are split over threads; call from one thread at a time.

#include <map>
#include <memory>

#include "render/Renderer.hpp"

namespace slabcast::render {

class ReferenceRenderer final : public Renderer {
  public:
    explicit ReferenceRenderer(int threads = 0);  // 0: one per hardware thread

    std::string name() const override { return "reference"; }
    proto::Result<int> addVolume(std::shared_ptr<const volume::Volume> volume) override;
    proto::Result<StereoPair> render(int volumeId, const proto::View& view, const RenderOptions& options,
                                     RenderStats* stats = nullptr) override;

    // Trilinear value between voxel centres, edge value beyond the outermost centres; the caller
    // checks that p is inside the box. Public for tests.
    static double sample(const volume::Volume& volume, const glm::dvec3& pMm);

    // One pixel's projected display value g in [0, 1] (0 when no plane gives a sample).
    static double pixelValue(const volume::Volume& volume, const proto::StereoGeometry& geometry,
                             const proto::View& view, proto::Eye eye, int u, int v);

  private:
    int mThreads;
    std::map<int, std::shared_ptr<const volume::Volume>> mVolumes;
};

}  // namespace slabcast::render
