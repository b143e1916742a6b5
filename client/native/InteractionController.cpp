#include "InteractionController.hpp"

#include <algorithm>
#include <cmath>

#include "InteractionConstants.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::viewer {

using nlohmann::json;

namespace {

// The documented range of a view field, so input can never produce a value the server refuses.
double clampField(const std::string& path, double value) {
    for (const auto& f : proto::viewFieldSpecs()) {
        if (f.path == path) {
            return std::clamp(value, f.min, f.max);
        }
    }
    return value;
}

// Merges b into a (objects merge; values and arrays replace).
void mergeInto(json& a, const json& b) {
    for (const auto& [k, v] : b.items()) {
        if (v.is_object() && a.contains(k) && a[k].is_object()) {
            mergeInto(a[k], v);
        } else {
            a[k] = v;
        }
    }
}

}  // namespace

void InteractionController::setContext(const proto::View& view, const json& volume, int displayWidthPx) {
    if (!mPending) {
        mWorking = view;
    }
    mVolume = volume;
    mDisplayWidthPx = std::max(1, displayWidthPx);
}

double InteractionController::sliceMm() const {
    if (mVolume.is_object() && mVolume.contains("spacing_mm") && mVolume["spacing_mm"].size() == 3) {
        return mVolume["spacing_mm"][2].get<double>();
    }
    return 1.0;
}

void InteractionController::change(const json& patch) {
    proto::View next = mWorking;
    if (!proto::applyViewPatch(next, patch)) {
        return;  // clamped values make this a bug, not input; drop it rather than send it
    }
    mWorking = next;
    if (!mPending) {
        mPending = Command{};
    }
    mergeInto(mPending->patch, patch);
}

void InteractionController::drag(Drag kind, double dx, double dy) {
    const auto& v = mWorking;
    switch (kind) {
        case Drag::WindowLevel: {
            const double width = clampField(
                "window.width", v.window.width * std::exp(dx * interaction::WINDOW_WIDTH_GAIN_PER_PX));
            const double level =
                clampField("window.level", v.window.level + dy * std::max(1.0, v.window.width) *
                                                                interaction::WINDOW_LEVEL_GAIN_PER_PX);
            change({{"window", {{"level", level}, {"width", width}}}});
            break;
        }
        case Drag::Rotate:
            change({{"rotation",
                     {{"x_deg", v.rotation.xDeg + dy * interaction::ROTATION_DEG_PER_PX},
                      {"y_deg", v.rotation.yDeg + dx * interaction::ROTATION_DEG_PER_PX}}}});
            break;
        case Drag::Pan: {
            double extent = interaction::PAN_EXTENT_MM_UNKNOWN;
            if (mVolume.is_object() && mVolume.contains("dims") && mVolume.contains("spacing_mm")) {
                extent = std::max(mVolume["dims"][0].get<double>() * mVolume["spacing_mm"][0].get<double>(),
                                  mVolume["dims"][1].get<double>() * mVolume["spacing_mm"][1].get<double>());
            }
            const double mmPerPx = extent / v.zoom / mDisplayWidthPx;
            change({{"pan_mm",
                     {clampField("pan_mm", v.panMm[0] - dx * mmPerPx),
                      clampField("pan_mm", v.panMm[1] - dy * mmPerPx)}}});
            break;
        }
        case Drag::Zoom:
            zoomBy(std::exp(-dy * interaction::ZOOM_DRAG_GAIN_PER_PX));
            break;
        case Drag::None:
            break;
    }
}

void InteractionController::slabSteps(double steps) {
    change({{"slab",
             {{"center_mm", clampField("slab.center_mm", mWorking.slab.centerMm + steps * sliceMm())}}}});
}

void InteractionController::thicknessSteps(double steps) {
    const double t = mWorking.slab.thicknessMm.value_or(sliceMm());
    change({{"slab",
             {{"thickness_mm",
               clampField("slab.thickness_mm", t * std::pow(interaction::THICKNESS_STEP, steps))}}}});
}

void InteractionController::zoomBy(double factor) {
    change({{"zoom", clampField("zoom", mWorking.zoom * factor)}});
}

void InteractionController::cycleMode() {
    const char* next = mWorking.mode == proto::ProjectionMode::Mip     ? "minip"
                       : mWorking.mode == proto::ProjectionMode::MinIp ? "mean"
                                                                       : "mip";
    change({{"mode", next}});
}

void InteractionController::preset(const std::string& name) {
    const auto p = proto::findWindowPreset(name);
    if (!p) {
        return;
    }
    // Sent as the preset's view (window, and mode and slab where it sets them), so the command is
    // complete even for a server that ignores presets.
    change(proto::presetViewPatch(*p));
    mPending->preset = name;
}

void InteractionController::parallaxSteps(double steps) {
    change({{"stereo",
             {{"parallax_deg",
               clampField("stereo.parallax_deg",
                          mWorking.stereo.parallaxDeg + interaction::PARALLAX_STEP_DEG * steps)}}}});
}

void InteractionController::reset(const proto::View& defaults) {
    json all = proto::viewToJson(defaults);
    all["image"] =
        proto::viewToJson(mWorking)["image"];  // the size is the window's business, not the reader's
    change(all);
}

std::optional<InteractionController::Command> InteractionController::take() {
    auto c = std::move(mPending);
    mPending.reset();
    return c;
}

}  // namespace slabcast::viewer
