#include "LinkReadout.hpp"

#include <cstdio>

namespace slabcast::viewer {
namespace {

std::string fixed(double v, int digits) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
    return buf;
}

std::string rateText(double bitsPerSecond) {
    return bitsPerSecond >= 1e6 ? fixed(bitsPerSecond / 1e6, 1) + " Mbit/s"
                                : fixed(bitsPerSecond / 1e3, 0) + " kbit/s";
}

double number(const nlohmann::json& o, const char* key) {
    const auto it = o.find(key);
    return it != o.end() && it->is_number() ? it->get<double>() : 0.0;
}

}  // namespace

std::string linkReadoutText(const nlohmann::json& link,
                            const std::optional<ViewerSession::Received>& received, int sessionJpegQuality) {
    std::string text;
    const auto add = [&](const std::string& part) { text += (text.empty() ? "" : ", ") + part; };
    if (link.is_object()) {
        const double rate = number(link, "rate_bytes_per_s");
        add(rate > 0
                ? "link " + rateText(rate * 8) + ", queue " + fixed(number(link, "queue_delay_ms"), 0) + " ms"
                : std::string("link not measured yet"));
        if (const double rtt = number(link, "rtt_ms"); rtt > 0) {
            add("rtt " + fixed(rtt, rtt < 10 ? 1 : 0) + " ms");
        }
        if (const auto q = link.find("interactive_jpeg_quality"); q != link.end() && q->is_number_integer()) {
            const int quality = q->get<int>();
            add("interactive jpeg q" + std::to_string(quality) +
                (sessionJpegQuality > 0 && quality < sessionJpegQuality ? " (link-limited)" : ""));
        }
        // jpeg_ls: the slow link's lossless encoding (settings slow_link_encoding) chosen for finals.
        if (const auto f = link.find("final_encoding");
            f != link.end() && f->is_string() && *f == "jpeg_ls") {
            add("finals jpeg_ls (slow link)");
        }
    }
    if (received) {
        text += (text.empty() ? "" : "   ") + std::string("received ") +
                fixed(received->bytesPerPair / 1000, 0) + " kB a pair, " + rateText(received->bitsPerSecond);
    }
    return text;
}

}  // namespace slabcast::viewer
