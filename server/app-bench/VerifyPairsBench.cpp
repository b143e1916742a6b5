// slabcast-bench verify-pairs: the error of pairs a client received, measured independently of the
// server. slabcast-load --save-pairs DIR saved them as they arrived (each payload as sent, its header's
// quality setting and reported error, and the full view it shows); this renders each view with the
// float64 reference renderer, decodes the payloads as a client does, upscales an interactive pair
// as the clients show it, and measures the error with the quality table's ImageError. Per quality
// setting it prints the error the server reported beside the one measured here, and how far apart
// they are; for final pairs, the share of pixels within 1 count of the reference.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "BenchCommands.hpp"
#include "BenchSteps.hpp"
#include "render/ImageError.hpp"
#include "render/ReferenceRenderer.hpp"
#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/proto/ViewCodec.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::bench {

namespace {

using nlohmann::json;

proto::Result<std::vector<uint8_t>> readBytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return proto::makeError(proto::ErrorCode::NotFound, "cannot read " + path.string());
    }
    return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

struct SettingRow {
    int pairs = 0;
    double reportedSum = 0;
    int reportedCount = 0;
    std::vector<quality::ImageError> errors;
    std::vector<double> ratios;  // per pair: reported / measured
};

// One saved pair's error against the reference: its setting's key (-1: final) and the error.
proto::Result<quality::ImageError> measure(const std::filesystem::path& dir, const json& meta,
                                           render::ReferenceRenderer& reference, int volumeId) {
    proto::View view;
    if (auto r = proto::applyViewPatch(view, meta.at("view")); !r) {
        return r.error();
    }
    auto encoding = proto::encodingFromName(meta.at("encoding").get<std::string>());
    if (!encoding) {
        return proto::makeError(proto::ErrorCode::BadField, "unknown encoding in " + meta.dump());
    }
    auto ref = reference.render(volumeId, view, {});
    if (!ref) {
        return ref.error();
    }
    const bool mono = meta.value("mono", false);
    std::vector<quality::ImageError> eyes;
    for (int eye = 0; eye < (mono ? 1 : 2); ++eye) {
        auto bytes = readBytes(dir / meta.at(eye == 0 ? "left" : "right").get<std::string>());
        if (!bytes) {
            return bytes.error();
        }
        auto image = payload::ImageDecoder::decode(*bytes, *encoding, meta.at("width").get<int>(),
                                                   meta.at("height").get<int>(), meta.at("bits").get<int>());
        if (!image) {
            return image.error();
        }
        auto e = quality::compareToReference(*image, eye == 0 ? ref->left : ref->right, false);
        if (!e) {
            return e.error();
        }
        eyes.push_back(*e);
    }
    return quality::combine(eyes);
}

}  // namespace

int runVerifyPairs(const VerifyPairsOptions& o) {
    const std::shared_ptr<const volume::Volume> loaded = loadBenchVolume("verify-pairs", o.volume);
    if (!loaded) {
        return 2;
    }
    render::ReferenceRenderer reference;
    auto refId = reference.addVolume(loaded);
    if (!refId) {
        std::fprintf(stderr, "slabcast-bench verify-pairs: %s\n", refId.error().message.c_str());
        return 1;
    }
    std::vector<std::filesystem::path> metas;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(o.pairs, ec)) {
        if (entry.path().extension() == ".json") {
            metas.push_back(entry.path());
        }
    }
    if (ec || metas.empty()) {
        std::fprintf(stderr, "slabcast-bench verify-pairs: no saved pairs in %s%s\n", o.pairs.c_str(),
                     ec ? (": " + ec.message()).c_str() : "");
        return 2;
    }
    std::sort(metas.begin(), metas.end());
    std::map<int, SettingRow> rows;  // setting (-1: final pairs) -> what was measured
    json perPair = json::array();
    int failures = 0;
    for (const auto& path : metas) {
        json meta;
        try {
            std::ifstream in(path);
            meta = json::parse(in);
        } catch (const json::exception& e) {
            std::fprintf(stderr, "# %s: %s\n", path.c_str(), e.what());
            ++failures;
            continue;
        }
        auto error = measure(o.pairs, meta, reference, *refId);
        if (!error) {
            std::fprintf(stderr, "# %s: %s\n", path.c_str(), error.error().message.c_str());
            ++failures;
            continue;
        }
        const bool final = meta.value("final", false);
        const int key = final ? -1 : (meta["setting"].is_number() ? meta["setting"].get<int>() : 255);
        perPair.push_back({{"file", path.filename().string()},
                           {"seq", meta.value("seq", 0)},
                           {"setting", key < 0 ? json("final") : json(key)},
                           {"reported_error_counts", meta.value("reported_error_counts", json())},
                           {"measured_mean_error_counts", error->meanAbsCounts},
                           {"measured_max_error_counts", error->maxCounts}});
        SettingRow& row = rows[key];
        row.pairs++;
        row.errors.push_back(*error);
        if (!final && meta["reported_error_counts"].is_number()) {
            const double reported = meta["reported_error_counts"].get<double>();
            row.reportedSum += reported;
            row.reportedCount++;
            if (error->meanAbsCounts > 0) {
                row.ratios.push_back(reported / error->meanAbsCounts);
            }
        }
    }

    std::printf("# slabcast-bench verify-pairs: %zu saved pairs in %s, volume %s\n", metas.size(),
                o.pairs.c_str(), o.volume.c_str());
    std::printf("# measured: decoded, upscaled as the clients show it, against the float64 reference\n");
    std::printf("| %-8s | %5s | %13s | %13s | %14s | %16s | %10s |\n", "setting", "pairs", "reported mean",
                "measured mean", "reported/meas.", "pairs within 20%", "<=1 count");
    std::printf(
        "|----------|-------|---------------|---------------|----------------|------------------|------------"
        "|\n");
    json out = json::array();
    for (const auto& [key, row] : rows) {
        const quality::ImageError all = quality::combine(row.errors);
        const double reported = row.reportedCount > 0 ? row.reportedSum / row.reportedCount : NAN;
        const auto within = std::count_if(row.ratios.begin(), row.ratios.end(),
                                          [](double r) { return std::abs(r - 1) <= 0.2; });
        const std::string name = key < 0 ? "final" : key == 255 ? "fixed" : "step " + std::to_string(key);
        const std::string ratio = std::isfinite(reported) && all.meanAbsCounts > 0
                                      ? std::to_string(reported / all.meanAbsCounts).substr(0, 5)
                                      : "-";
        std::printf("| %-8s | %5d | %13s | %13.3f | %14s | %8ld of %5zu | %9.3f%% |\n", name.c_str(),
                    row.pairs, std::isfinite(reported) ? std::to_string(reported).substr(0, 6).c_str() : "-",
                    all.meanAbsCounts, ratio.c_str(), static_cast<long>(within), row.ratios.size(),
                    100 * (1 - all.shareOver1));
        out.push_back({{"setting", key < 0 ? json("final") : json(key)},
                       {"pairs", row.pairs},
                       {"reported_mean_error_counts", std::isfinite(reported) ? json(reported) : json()},
                       {"measured_mean_error_counts", all.meanAbsCounts},
                       {"measured_max_error_counts", all.maxCounts},
                       {"share_within_1_count", 1 - all.shareOver1},
                       {"pairs_within_20_percent", within},
                       {"pairs_with_a_report", row.ratios.size()}});
    }
    if (!o.out.empty()) {
        std::ofstream(o.out) << json{{"volume", o.volume}, {"settings", out}, {"pairs", perPair}}.dump(2)
                             << "\n";
    }
    return failures > 0 ? 1 : 0;
}

}  // namespace slabcast::bench
