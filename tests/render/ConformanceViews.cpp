#include "ConformanceViews.hpp"

#include <map>
#include <tuple>

namespace slabcast::rendertest {

namespace {

constexpr ProjectionMode ALL_MODES[] = {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean};

std::string modeName(ProjectionMode m) {
    return std::string(proto::projectionModeName(m));
}

const RenderOptions NO_CACHE{.useProjectionCache = false};

}  // namespace

std::shared_ptr<const volume::Volume> structuredForRun() {
    static const auto vol = structuredVolume();
    return vol;
}

std::shared_ptr<const volume::Volume> randomForRun(glm::ivec3 dims, glm::dvec3 spacing, uint32_t seed) {
    static std::map<std::tuple<int, int, int, uint32_t>, std::shared_ptr<const volume::Volume>> made;
    auto& v = made[{dims.x, dims.y, dims.z, seed}];
    if (!v) {
        v = testvol::randomVolume(dims, spacing, -1000, 1000, seed);
    }
    return v;
}

std::shared_ptr<const volume::Volume> uniformForRun(glm::ivec3 dims, glm::dvec3 spacing, int hu) {
    static std::map<std::tuple<int, int, int, int>, std::shared_ptr<const volume::Volume>> made;
    auto& v = made[{dims.x, dims.y, dims.z, hu}];
    if (!v) {
        v = testvol::uniformVolume(dims, spacing, static_cast<int16_t>(hu));
    }
    return v;
}

std::string rotationText(View::Rotation r) {
    return "rotation " + std::to_string(r.xDeg) + "," + std::to_string(r.yDeg);
}

void allModesFalloffRotationBitsParallaxViews(const ConformanceViewSink& add) {
    for (ProjectionMode mode : ALL_MODES) {
        for (double falloff : {0.0, 0.08}) {
            for (int rot = 0; rot < 2; ++rot) {
                for (int bits : {8, 16}) {
                    for (double parallax : {0.0, 10.0}) {
                        View v = baseView();
                        v.mode = mode;
                        v.depthFalloffPerMm = falloff;
                        v.rotation = rot ? View::Rotation{20, 30} : View::Rotation{0, 0};
                        v.image.bits = bits;
                        v.stereo.parallaxDeg = parallax;
                        add({structuredForRun(), v,
                             modeName(mode) + " b=" + std::to_string(falloff) +
                                 " rot=" + std::to_string(rot) + " bits=" + std::to_string(bits) +
                                 " parallax=" + std::to_string(parallax),
                             NO_CACHE});
                    }
                }
            }
        }
    }
}

void zoomPanAndSlabPositionViews(const ConformanceViewSink& add) {
    struct Zoom {
        double zoom, panX, panY, centre, thickness;
    };
    for (const Zoom& c : {Zoom{2.5, 3, -2, 4, 7}, Zoom{0.4, -10, 5, -12, 40}, Zoom{1, 0, 0, 14, 5},
                          Zoom{7, 1.3, 0.7, 0, 2.5}}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            View v = baseView();
            v.mode = mode;
            v.zoom = c.zoom;
            v.panMm = {c.panX, c.panY};
            v.slab.centerMm = c.centre;
            v.slab.thicknessMm = c.thickness;
            v.rotation = {-15, 40};
            v.stereo.parallaxDeg = 3;
            add({structuredForRun(),
                 v,
                 "zoom " + std::to_string(c.zoom) + " centre " + std::to_string(c.centre),
                 {}});
        }
    }
}

// Zoomed far out and far in, and panned partly and wholly off the volume, straight and rotated.
void extremeZoomAndPanOffTheVolumeViews(const ConformanceViewSink& add) {
    struct Pan {
        double zoom, panX, panY;
    };
    for (const Pan& c : {Pan{0.3, 0, 0}, Pan{6, 0, 0}, Pan{6, 9, -8}, Pan{1, 15, -10}, Pan{1, 400, 0},
                         Pan{0.3, -1000, 1000}}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{25, -35}}) {
            View v = baseView();
            v.zoom = c.zoom;
            v.panMm = {c.panX, c.panY};
            v.rotation = r;
            v.stereo.parallaxDeg = 2;
            add({structuredForRun(),
                 v,
                 "zoom " + std::to_string(c.zoom) + " pan " + std::to_string(c.panX) + "," +
                     std::to_string(c.panY) + " " + rotationText(r),
                 {}});
        }
    }
}

void steepRotationsViews(const ConformanceViewSink& add) {
    for (View::Rotation r : {View::Rotation{90, 0}, View::Rotation{0, 90}, View::Rotation{180, 0},
                             View::Rotation{135, -60}, View::Rotation{-89.9, 0.5}}) {
        View v = baseView();
        v.rotation = r;
        v.stereo.parallaxDeg = 1;
        v.slab.thicknessMm = 12;
        add({structuredForRun(), v, rotationText(r), {}});
    }
}

// Rotation about x alone keeps image rows along volume x (the CPU kernel's row path); rotation about
// y alone, or both, does not (its general path). Every mode, with and without falloff.
void rotationAboutXOnlyAndAboutYViews(const ConformanceViewSink& add) {
    for (View::Rotation r : {View::Rotation{15, 0}, View::Rotation{-35, 0}, View::Rotation{60, 0},
                             View::Rotation{0, 15}, View::Rotation{0, -35}, View::Rotation{0, 60}}) {
        for (ProjectionMode mode : ALL_MODES) {
            for (double falloff : {0.0, 0.05}) {
                View v = baseView();
                v.rotation = r;
                v.mode = mode;
                v.depthFalloffPerMm = falloff;
                v.stereo.parallaxDeg = 3;
                add({structuredForRun(), v,
                     rotationText(r) + " " + modeName(mode) + " b=" + std::to_string(falloff), NO_CACHE});
            }
        }
    }
}

// Volumes one voxel wide, one row high or one slice deep: the edges are everywhere.
void oneVoxelThickVolumesViews(const ConformanceViewSink& add) {
    for (glm::ivec3 dims : {glm::ivec3{1, 5, 4}, glm::ivec3{5, 1, 4}, glm::ivec3{5, 4, 1}}) {
        const auto vol = randomForRun(dims, {1.5, 1.25, 2}, 11);
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{30, 0}, View::Rotation{20, 30}}) {
            for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
                View v = baseView();
                v.image = {24, 20, 8};
                v.window = {0, 2000};
                v.mode = mode;
                v.rotation = r;
                v.zoom = 3;
                v.slab.thicknessMm = 6;
                v.stereo.parallaxDeg = 2;
                add({vol,
                     v,
                     std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" + std::to_string(dims.z) +
                         " " + rotationText(r) + " " + modeName(mode),
                     {}});
            }
        }
    }
}

// Image widths that are not a multiple of any SIMD width, and the one-pixel-wide image.
void imageWidthsNotAMultipleOfTheVectorViews(const ConformanceViewSink& add) {
    for (int width : {17, 33, 1}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{30, 0}, View::Rotation{20, 30}}) {
            View v = baseView();
            v.image.width = width;
            v.image.height = 13;
            v.rotation = r;
            v.stereo.parallaxDeg = 2;
            add({structuredForRun(), v, "width " + std::to_string(width) + " " + rotationText(r), {}});
        }
    }
}

void extremeValuesAndWindowsViews(const ConformanceViewSink& add) {
    for (int hu : {-32768, 32767}) {
        for (View::Window w :
             {View::Window{0, 1e-6}, View::Window{0, 1e-3}, View::Window{0, 1e5}, View::Window{1e4, 100},
              View::Window{-1e4, 100}, View::Window{double(hu), 1e-6}}) {
            for (ProjectionMode mode : ALL_MODES) {
                View v = baseView();
                v.image.width = 9;
                v.image.height = 7;
                v.window = w;
                v.mode = mode;
                v.stereo.parallaxDeg = 0;
                v.slab.thicknessMm = 2;
                add({uniformForRun({5, 4, 3}, {1, 1, 1}, hu),
                     v,
                     "hu " + std::to_string(hu) + " window " + std::to_string(w.level) + "/" +
                         std::to_string(w.width),
                     {}});
            }
        }
    }
}

void tinyVolumesAndImagesViews(const ConformanceViewSink& add) {
    View v = baseView();
    v.window = {0, 1000};
    add({uniformForRun({1, 1, 1}, {0.5, 0.7, 3}, 300), v, "1x1x1 volume", {}});
    v.image.width = 1;
    v.image.height = 1;
    v.stereo.parallaxDeg = 0;
    add({structuredForRun(), v, "1x1 image", {}});
}

// Windows at the limits messages.json allows: widths of 1e-6 and 1e7 HU, levels of -1e5 and 1e5, on
// the structured volume (every mode; 8 and 16 bits).
void stabilityWindowsAtTheSchemaLimitsViews(const ConformanceViewSink& add) {
    for (View::Window w :
         {View::Window{0, 1e-6}, View::Window{-300, 1e-6}, View::Window{0, 1e7}, View::Window{-1e5, 1500},
          View::Window{1e5, 1500}, View::Window{-1e5, 1e7}, View::Window{1e5, 1e-6}}) {
        for (ProjectionMode mode : ALL_MODES) {
            for (int bits : {8, 16}) {
                View v = baseView();
                v.image = {24, 18, bits};
                v.window = w;
                v.mode = mode;
                v.rotation = {20, 30};
                add({structuredForRun(),
                     v,
                     modeName(mode) + " window " + std::to_string(w.level) + "/" + std::to_string(w.width) +
                         " bits " + std::to_string(bits),
                     {}});
            }
        }
    }
}

// Depth falloff of 0, a gentle one and the schema's 1000/mm (exp(-b t/N) underflows at once: a mip
// then shows nothing, a mean only its first valid plane), with and without the cache.
void stabilityFalloffViews(const ConformanceViewSink& add) {
    for (double falloff : {0.0, 0.01, 1.0, 1000.0}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            for (bool cache : {false, true}) {
                View v = baseView();
                v.image = {32, 24, 8};
                v.mode = mode;
                v.depthFalloffPerMm = falloff;
                v.rotation = {10, -15};
                add({structuredForRun(),
                     v,
                     modeName(mode) + " falloff " + std::to_string(falloff) + (cache ? " cached" : ""),
                     {.useProjectionCache = cache}});
            }
        }
    }
}

// Rays grazing the planes (rotations a hair from 90 degrees) and parallel to them (exactly 90: no
// sample, GEOMETRY.md), and the zero-parallax plane turned edge-on.
void stabilityGrazingAndParallelRaysViews(const ConformanceViewSink& add) {
    for (View::Rotation r : {View::Rotation{89.999, 0}, View::Rotation{0, 89.999}, View::Rotation{-89.99, 30},
                             View::Rotation{90, 0}, View::Rotation{0, -90}, View::Rotation{270, 90}}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            View v = baseView();
            v.image = {32, 24, 8};
            v.rotation = r;
            v.mode = mode;
            v.slab.thicknessMm = 20;
            add({structuredForRun(), v, modeName(mode) + " " + rotationText(r), {}});
        }
    }
}

// Zoom at the schema's limits: 1e-3 (the volume is a speck in the image) and 1e3 (a voxel fills it).
void stabilityZoomAtTheSchemaLimitsViews(const ConformanceViewSink& add) {
    for (double zoom : {0.001, 1000.0}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{20, 30}}) {
            for (double panX : {0.0, 0.37}) {
                View v = baseView();
                v.image = {40, 30, 16};
                v.zoom = zoom;
                v.panMm = {panX, -0.21};
                v.rotation = r;
                add({structuredForRun(),
                     v,
                     "zoom " + std::to_string(zoom) + " pan " + std::to_string(panX) + " " + rotationText(r),
                     {}});
            }
        }
    }
}

// The eye almost on the slab's centre (0.001 mm: most planes behind it) and 1e7 mm away (rays all
// but parallel to each other), with parallax.
void stabilityEyeDistanceViews(const ConformanceViewSink& add) {
    for (double distance : {0.001, 5.0, 1e7}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{20, 30}}) {
            View v = baseView();
            v.image = {32, 24, 8};
            v.stereo.distanceMm = distance;
            v.stereo.parallaxDeg = 5;
            v.rotation = r;
            v.mode = ProjectionMode::Mean;
            add({structuredForRun(), v, "distance " + std::to_string(distance) + " " + rotationText(r), {}});
        }
    }
}

void windowOnlyChangeViews(const ConformanceViewSink& add) {
    for (ProjectionMode mode : ALL_MODES) {
        for (View::Window w : {View::Window{-600, 1500}, View::Window{400, 1800}, View::Window{40, 80},
                               View::Window{0, 1e-3}}) {
            View v = baseView();
            v.mode = mode;
            v.rotation = {20, 30};
            v.depthFalloffPerMm = mode == ProjectionMode::Mip ? 0.0 : 0.05;
            v.window = w;
            add({structuredForRun(),
                 v,
                 "window " + std::to_string(w.level) + "/" + std::to_string(w.width) + " " + modeName(mode),
                 {}});
        }
    }
}

void cacheAndParallaxViews(const ConformanceViewSink& add) {
    View weighted = baseView();
    weighted.depthFalloffPerMm = 0.1;
    add({structuredForRun(), weighted, "weighted mip", {}});
    View turned = baseView();
    turned.rotation.yDeg = 10;
    add({structuredForRun(), turned, "rotated y 10", {}});
    View oneEye = baseView();
    oneEye.stereo.parallaxDeg = 0;
    oneEye.rotation = {10, 10};
    for (ProjectionMode mode : ALL_MODES) {
        oneEye.mode = mode;
        add({structuredForRun(), oneEye, "zero parallax " + modeName(mode), {}});
    }
}

void bigImageOfATinyVolumeViews(const ConformanceViewSink& add) {
    static const auto tiny = testvol::blobVolume({4, 4, 2}, {1, 1, 1}, {1, 2, 0}, 0);
    View v = baseView();
    v.image.width = 4096;
    v.image.height = 4096;
    v.stereo.parallaxDeg = 0;
    v.window = {0, 2000};
    v.slab.thicknessMm = 2;
    add({tiny, v, "4096x4096 of a tiny volume", {}});
}

// Uniform volumes: every sample is exactly hu, so a renderer must equal the reference exactly (see
// RoundsToNearestLikeTheReference and StabilitySixteenBitsAtTheWindowEdges).
void uniformVolumeViews(const ConformanceViewSink& add) {
    for (int hu : {-3, -2, -1, 0, 1, 2, 3, -501, -500, -499, 499, 500, 501}) {
        for (int bits : {8, 16}) {
            for (ProjectionMode mode : ALL_MODES) {
                View v = baseView();
                v.image = {8, 6, bits};
                v.window = {0, 1000};
                v.mode = mode;
                v.zoom = 2;  // every pixel inside the volume
                v.stereo.parallaxDeg = 0;
                v.slab.thicknessMm = 2;
                add({uniformForRun({6, 5, 4}, {1, 1, 1}, hu),
                     v,
                     "uniform " + std::to_string(hu) + " bits " + std::to_string(bits) + " " + modeName(mode),
                     {}});
            }
        }
    }
}

void emptySlabViews(const ConformanceViewSink& add) {
    for (ProjectionMode mode : ALL_MODES) {
        View v = baseView();
        v.slab.centerMm = 500;  // no plane meets the box
        v.mode = mode;
        add({structuredForRun(), v, "empty slab " + modeName(mode), {}});
    }
}

// One plane, and 16384 (proto::MAX_SLAB_PLANES) planes all inside the box: 64 a slice through 256
// slices, so a mean sums 16384 samples in float.
void onePlaneAndTheMostPlanesViews(const ConformanceViewSink& add) {
    const auto tall = randomForRun({8, 6, 256}, {1.5, 2, 0.5}, 11);
    for (ProjectionMode mode : ALL_MODES) {
        View v = baseView();
        v.image = {12, 10, 16};
        v.mode = mode;
        v.window = {0, 2000};
        v.stereo.parallaxDeg = 0;
        v.slab.samplesPerSlice = 64;
        v.slab.thicknessMm = 128;  // the whole volume: 128 mm * 64 / 0.5 mm = 16384 planes
        add({tall, v, modeName(mode) + " 16384 planes", NO_CACHE});
        v.slab.samplesPerSlice = 0.01;
        v.slab.thicknessMm = 0.01;
        add({tall, v, modeName(mode) + " one plane", NO_CACHE});
    }
}

void everyConformanceView(const ConformanceViewSink& add) {
    for (ConformanceViewList list : {allModesFalloffRotationBitsParallaxViews,
                                     zoomPanAndSlabPositionViews,
                                     extremeZoomAndPanOffTheVolumeViews,
                                     steepRotationsViews,
                                     rotationAboutXOnlyAndAboutYViews,
                                     oneVoxelThickVolumesViews,
                                     imageWidthsNotAMultipleOfTheVectorViews,
                                     extremeValuesAndWindowsViews,
                                     tinyVolumesAndImagesViews,
                                     stabilityWindowsAtTheSchemaLimitsViews,
                                     stabilityFalloffViews,
                                     stabilityGrazingAndParallelRaysViews,
                                     stabilityZoomAtTheSchemaLimitsViews,
                                     stabilityEyeDistanceViews,
                                     windowOnlyChangeViews,
                                     cacheAndParallaxViews,
                                     bigImageOfATinyVolumeViews,
                                     uniformVolumeViews,
                                     emptySlabViews,
                                     onePlaneAndTheMostPlanesViews}) {
        list(add);
    }
}

}  // namespace slabcast::rendertest
