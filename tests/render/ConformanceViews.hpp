#pragma once
// The conformance suite's views, listed once: RendererConformanceTest matches each against the float64
// reference, and BrickSkipTest casts each with and without the skip. A view added to a list below
// is tested by both.
//
// Each list is one conformance test's views (its name without "MatchReference"). The views of the
// tests that check more than a match (the cache, exact rounding, black slabs, the plane count, the
// big image) are listed there too, so that the skip sees them; those tests keep their own checks.

#include <functional>
#include <memory>
#include <string>

#include "RenderComparison.hpp"

namespace slabcast::rendertest {

struct ConformanceView {
    std::shared_ptr<const volume::Volume> volume;
    View view;
    std::string name;
    RenderOptions options;
};

using ConformanceViewSink = std::function<void(const ConformanceView&)>;
using ConformanceViewList = void (*)(const ConformanceViewSink&);

// The volumes, one instance each for the run, so that the reference pairs of a view are made once.
std::shared_ptr<const volume::Volume> structuredForRun();
std::shared_ptr<const volume::Volume> randomForRun(glm::ivec3 dims, glm::dvec3 spacing, uint32_t seed);
std::shared_ptr<const volume::Volume> uniformForRun(glm::ivec3 dims, glm::dvec3 spacing, int hu);

std::string rotationText(View::Rotation r);

// Matched against the reference as they are.
void allModesFalloffRotationBitsParallaxViews(const ConformanceViewSink& add);
void zoomPanAndSlabPositionViews(const ConformanceViewSink& add);
void extremeZoomAndPanOffTheVolumeViews(const ConformanceViewSink& add);
void steepRotationsViews(const ConformanceViewSink& add);
void rotationAboutXOnlyAndAboutYViews(const ConformanceViewSink& add);
void oneVoxelThickVolumesViews(const ConformanceViewSink& add);
void imageWidthsNotAMultipleOfTheVectorViews(const ConformanceViewSink& add);
void extremeValuesAndWindowsViews(const ConformanceViewSink& add);
void tinyVolumesAndImagesViews(const ConformanceViewSink& add);
void stabilityWindowsAtTheSchemaLimitsViews(const ConformanceViewSink& add);
void stabilityFalloffViews(const ConformanceViewSink& add);
void stabilityGrazingAndParallelRaysViews(const ConformanceViewSink& add);
void stabilityZoomAtTheSchemaLimitsViews(const ConformanceViewSink& add);
void stabilityEyeDistanceViews(const ConformanceViewSink& add);

// Cast by the tests with checks of their own.
void windowOnlyChangeViews(const ConformanceViewSink& add);  // the cache's windows
void cacheAndParallaxViews(const ConformanceViewSink& add);  // weighted mip, two cached views, one eye
void bigImageOfATinyVolumeViews(const ConformanceViewSink& add);
void uniformVolumeViews(const ConformanceViewSink& add);  // exact rounding, 16 bits at the edges
void emptySlabViews(const ConformanceViewSink& add);
void onePlaneAndTheMostPlanesViews(const ConformanceViewSink& add);

// Every list above, in this order.
void everyConformanceView(const ConformanceViewSink& add);

}  // namespace slabcast::rendertest
