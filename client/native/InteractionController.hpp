#pragma once
// Reading-room interaction as partial views, independent of the window system: drags, wheel notches
// and keys become changes of the view, gathered until take() so that a burst of input events costs one
// view command. Values are clamped to the ranges of proto/messages.json. Main thread.

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "slabcast/proto/View.hpp"

namespace slabcast::viewer {

class InteractionController {
  public:
    enum class Drag { None, WindowLevel, Rotate, Pan, Zoom };
    struct Command {
        nlohmann::json patch = nlohmann::json::object();
        std::string preset;  // empty: none
    };

    // The view the next changes build on (the session's), the open volume's catalogue entry (for the
    // slice spacing and the extent) and how many pixels the image spans on screen (for pan).
    void setContext(const proto::View& view, const nlohmann::json& volume, int displayWidthPx);

    // dx, dy in screen pixels (right and down positive).
    void drag(Drag kind, double dx, double dy);
    void slabSteps(double steps);       // one slice spacing a step
    void thicknessSteps(double steps);  // 15 % a step
    void zoomBy(double factor);
    void cycleMode();
    void preset(const std::string& name);
    void parallaxSteps(double steps);  // 0.25 degrees a step
    void reset(const proto::View& defaults);

    bool pending() const { return mPending.has_value(); }
    std::optional<Command> take();
    const proto::View& working() const { return mWorking; }

  private:
    void change(const nlohmann::json& patch);
    double sliceMm() const;

    proto::View mWorking = proto::View::defaults();
    nlohmann::json mVolume;
    int mDisplayWidthPx = 512;
    std::optional<Command> mPending;
};

}  // namespace slabcast::viewer
