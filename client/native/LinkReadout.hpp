#pragma once
// The overlay's link line: what the server's congestion control measured for this session (the
// stats reply's `link`, which ViewerSession asks for once a second) and what this viewer received,
// so that a reader on a slow link sees why the pictures are smaller or coarser. The browser page's
// readout says the same (client/web/js/linkReadout.js).

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "ViewerSession.hpp"

namespace slabcast::viewer {

// "link 4.8 Mbit/s, queue 12 ms, rtt 41 ms, interactive jpeg q60 (link-limited)   received 148 kB a
// pair, 3.1 Mbit/s"; what is not known yet is left out (empty: nothing known). sessionJpegQuality:
// the quality the session asked for (a lower interactive one was the link's choice).
std::string linkReadoutText(const nlohmann::json& link,
                            const std::optional<ViewerSession::Received>& received, int sessionJpegQuality);

}  // namespace slabcast::viewer
