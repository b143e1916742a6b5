// VolumeCalibrations: one calibration per volume and interactive encoding loss, its errors and
// metrics after a measurement, and a shown pair decoded and compared as its client shows it.

#include <gtest/gtest.h>

#include "FakeRendering.hpp"
#include "session/VolumeCalibrations.hpp"
#include "slabcast/payload/ImageEncoder.hpp"

namespace slabcast::session {
namespace {

using slabcast::testing::uniformImage;

struct Calibrations {
    Catalog catalog;
    ServerMetrics metrics;
    QualityLadder ladder = QualityLadder::builtIn();
    VolumeCalibrations c{catalog, ladder, metrics};
    Calibrations() {
        catalog.add("chest", "/data/chest", true);
        catalog.add("head", "/data/head", true);
        std::vector<std::pair<std::string, double>> steps;
        for (std::size_t i = 0; i < ladder.steps().size(); ++i) {
            steps.emplace_back("step" + std::to_string(i), ladder.steps()[i].meanErrorCounts);
        }
        metrics.setQualityLadder(std::move(steps));  // /metrics lists the steps it knows
    }
};

// The image encoded as a session's pair would be, in both eyes.
EncodedPair encoded(const payload::GreyImage& image, proto::Encoding encoding, int quality = 0) {
    payload::ImageEncoder encoder;
    auto bytes = encoder.encode(image, encoding, quality);
    EXPECT_TRUE(bytes);
    EncodedPair pair;
    pair.left = bytes.value().bytes;
    pair.right = bytes.value().bytes;
    pair.header.width = static_cast<uint32_t>(image.width);
    pair.header.height = static_cast<uint32_t>(image.height);
    pair.header.bits = static_cast<uint8_t>(bytes.value().bits);
    pair.header.encoding = encoding;
    pair.header.quality = static_cast<uint8_t>(quality);
    return pair;
}

TEST(VolumeCalibrationsTest, TheKeyIsTheVolumeAndWhatTheInteractiveEncodingLoses) {
    EXPECT_EQ(CalibrationKey::of(2, proto::Encoding::Raw, 85).loss, 0);
    EXPECT_EQ(CalibrationKey::of(2, proto::Encoding::ZstdDelta, 85).loss, 0);
    EXPECT_EQ(CalibrationKey::of(2, proto::Encoding::Png, 85).loss, 0);
    EXPECT_EQ(CalibrationKey::of(2, proto::Encoding::Jpeg, 85).loss, 85);
    EXPECT_EQ(CalibrationKey::of(2, proto::Encoding::Jpeg, 0).loss, 1);
    EXPECT_EQ(CalibrationKey::of(2, proto::Encoding::Jpeg, 300).loss, 100);
    EXPECT_EQ(CalibrationKey::of(2, proto::Encoding::Jpeg, 85).volumeIndex, 2);
    EXPECT_EQ(CalibrationKey::of(2, proto::Encoding::Raw, 85),
              CalibrationKey::of(2, proto::Encoding::Png, 10));
    EXPECT_EQ(CalibrationKey::of(0, proto::Encoding::Raw, 0).label(), "lossless");
    EXPECT_EQ(CalibrationKey::of(0, proto::Encoding::Jpeg, 70).label(), "jpeg70");
}

TEST(VolumeCalibrationsTest, AMeasurementMovesOnlyItsOwnCalibrationAndIsPublished) {
    Calibrations t;
    ASSERT_GE(t.ladder.steps().size(), 2u);
    const CalibrationKey chestRaw = CalibrationKey::of(0, proto::Encoding::Raw, 0);
    const CalibrationKey chestJpeg = CalibrationKey::of(0, proto::Encoding::Jpeg, 85);
    const CalibrationKey headRaw = CalibrationKey::of(1, proto::Encoding::Raw, 0);
    const std::vector<double> before = t.c.errors(chestRaw, false);
    ASSERT_EQ(before.size(), t.ladder.steps().size());
    const double measured = before[1] * 3 + 1;
    t.c.observe(chestRaw, 1, PairError{measured, 1.0});
    EXPECT_DOUBLE_EQ(t.c.errors(chestRaw, false)[1], measured);
    EXPECT_EQ(t.c.errors(chestJpeg, true)[1], ErrorCalibration{}.errors(t.ladder, true)[1]);
    EXPECT_EQ(t.c.errors(headRaw, false), before);
    const std::string text = t.metrics.prometheusText();
    EXPECT_NE(text.find("slabcast_quality_setting_error_counts{setting=\"step1\",volume=\"chest\","
                        "encoding=\"lossless\"}"),
              std::string::npos);
    EXPECT_NE(text.find("slabcast_quality_setting_error_measurements{setting=\"step1\",volume=\"chest\","
                        "encoding=\"lossless\"} 1"),
              std::string::npos);
    EXPECT_EQ(text.find("volume=\"head\""), std::string::npos);
}

TEST(VolumeCalibrationsTest, IdleMeasurementsAreAskedForUntilEveryKindIsMeasured) {
    Calibrations t;
    const CalibrationKey key = CalibrationKey::of(0, proto::Encoding::Raw, 0);
    ErrorCalibration reference;
    for (int i = 0; i < 100; ++i) {
        const std::optional<int> step = t.c.nextToMeasure(key);
        ASSERT_EQ(step, reference.nextToMeasure(t.ladder));
        if (!step) {
            return;
        }
        t.c.observe(key, *step, PairError{0.5, 1.0});
        reference.observe(*step, PairError{0.5, 1.0});
    }
    FAIL() << "still asking for measurements after 100";
}

TEST(VolumeCalibrationsTest, AShownPairIsComparedAsItsClientDecodesIt) {
    const payload::GreyImage accurate = uniformImage(16, 8, 100);
    const payload::StereoPair accuratePair{accurate, accurate};
    const EncodedPair same = encoded(accurate, proto::Encoding::Png);
    auto e = VolumeCalibrations::measureShown(same, accuratePair, false);
    ASSERT_TRUE(e);
    EXPECT_DOUBLE_EQ(e->meanAbsCounts, 0);
    EXPECT_DOUBLE_EQ(e->unsaturatedShare, 1);
    // Half the size, 20 counts off: upscaled to the accurate size, every pixel is 20 off.
    const EncodedPair off = encoded(uniformImage(8, 4, 120), proto::Encoding::Raw);
    e = VolumeCalibrations::measureShown(off, accuratePair, true);
    ASSERT_TRUE(e);
    EXPECT_NEAR(e->meanAbsCounts, 20, 1e-9);
}

TEST(VolumeCalibrationsTest, AShownPairThatDoesNotDecodeMeasuresNothing) {
    const payload::GreyImage accurate = uniformImage(16, 8, 100);
    // zstd, not PNG: OpenImageIO's PNG reader leaks its error text when libpng longjmps out of a
    // truncated file (a library defect LeakSanitizer reports in the ASan stage).
    EncodedPair broken = encoded(accurate, proto::Encoding::Zstd);
    broken.left.resize(broken.left.size() / 2);
    EXPECT_FALSE(VolumeCalibrations::measureShown(broken, payload::StereoPair{accurate, accurate}, false));
}

}  // namespace
}  // namespace slabcast::session
