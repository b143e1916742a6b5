// The one image file writer (payload::writeImageFile): what it writes reads back as written, it
// replaces an existing file, and a refused write leaves neither a partial file nor a temporary one.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "ScratchDir.hpp"
#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/payload/ImageFileWriter.hpp"

namespace slabcast::payload {
namespace {

namespace fs = std::filesystem;

class ImageFileWriter : public ::testing::Test {
  protected:
    std::vector<std::string> filesInDir() const {
        std::vector<std::string> names;
        for (const auto& entry : fs::directory_iterator(mDir)) {
            names.push_back(entry.path().filename().string());
        }
        std::sort(names.begin(), names.end());
        return names;
    }

    static std::vector<uint8_t> readBytes(const fs::path& path) {
        std::ifstream in(path, std::ios::binary);
        return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    }

    slabcast::testing::ScratchDir mScratch{"writer"};
    const fs::path mDir = mScratch.path();
};

GreyImage ramp(int width, int height, int bits) {
    GreyImage image{width, height, bits, std::vector<uint16_t>(static_cast<std::size_t>(width) * height)};
    const int maxValue = (1 << bits) - 1;
    for (std::size_t i = 0; i < image.pixels.size(); ++i) {
        image.pixels[i] = static_cast<uint16_t>((i * 2654435761u) % static_cast<std::size_t>(maxValue + 1));
    }
    return image;
}

TEST_F(ImageFileWriter, GreyImagesReadBackAtTheirOwnDepth) {
    for (int bits : {8, 16}) {
        SCOPED_TRACE(bits);
        const GreyImage image = ramp(19, 7, bits);
        const fs::path path = mDir / ("eye-" + std::to_string(bits) + ".png");
        auto written = writeGreyImage(path.string(), image);
        ASSERT_TRUE(written.hasValue()) << written.error().message;
        auto back = ImageDecoder::decode(readBytes(path), proto::Encoding::Png, 19, 7, bits);
        ASSERT_TRUE(back.hasValue()) << back.error().message;
        EXPECT_EQ(back->pixels, image.pixels);
    }
    EXPECT_EQ(filesInDir(), (std::vector<std::string>{"eye-16.png", "eye-8.png"}));
}

TEST_F(ImageFileWriter, ReplacesAnExistingFileWhole) {
    const fs::path path = mDir / "eye.png";
    ASSERT_TRUE(writeGreyImage(path.string(), ramp(40, 30, 8)).hasValue());
    const GreyImage small = ramp(3, 2, 8);
    ASSERT_TRUE(writeGreyImage(path.string(), small).hasValue());
    auto back = ImageDecoder::decode(readBytes(path), proto::Encoding::Png, 3, 2, 8);
    ASSERT_TRUE(back.hasValue()) << back.error().message;
    EXPECT_EQ(back->pixels, small.pixels);
    EXPECT_EQ(filesInDir(), std::vector<std::string>{"eye.png"});
}

TEST_F(ImageFileWriter, ARefusedWriteLeavesTheTargetAndNoTemporary) {
    const fs::path path = mDir / "eye.png";
    ASSERT_TRUE(writeGreyImage(path.string(), ramp(5, 5, 8)).hasValue());
    const std::vector<uint8_t> before = readBytes(path);

    GreyImage inconsistent = ramp(5, 5, 8);
    inconsistent.pixels.pop_back();
    EXPECT_FALSE(writeGreyImage(path.string(), inconsistent).hasValue());
    EXPECT_FALSE(writeImageFile(path.string(), {5, 5, 1, 12, before.data()}).hasValue());
    EXPECT_FALSE(
        writeImageFile((mDir / "eye.unknown-extension").string(), {1, 1, 1, 8, before.data()}).hasValue());
    auto missingFolder = writeGreyImage((mDir / "no-such-folder" / "eye.png").string(), ramp(5, 5, 8));
    ASSERT_FALSE(missingFolder.hasValue());
    EXPECT_EQ(missingFolder.error().code, proto::ErrorCode::IoError);

    EXPECT_EQ(readBytes(path), before);
    EXPECT_EQ(filesInDir(), std::vector<std::string>{"eye.png"});
}

TEST_F(ImageFileWriter, CheckNamesWhatCannotBeWritten) {
    EXPECT_TRUE(checkImageWritable((mDir / "left.png").string()).hasValue());
    auto noFolder = checkImageWritable((mDir / "missing" / "left.png").string());
    ASSERT_FALSE(noFolder.hasValue());
    EXPECT_EQ(noFolder.error().code, proto::ErrorCode::NotFound);
    auto folder = checkImageWritable(mDir.string());
    ASSERT_FALSE(folder.hasValue());
    EXPECT_EQ(folder.error().code, proto::ErrorCode::IoError);
    auto extension = checkImageWritable((mDir / "left.no-such-format").string());
    ASSERT_FALSE(extension.hasValue());
    EXPECT_EQ(extension.error().code, proto::ErrorCode::Unsupported);
    EXPECT_TRUE(filesInDir().empty());
}

}  // namespace
}  // namespace slabcast::payload
