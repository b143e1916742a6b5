// loadVolume's dispatch: what it does with names it cannot read.
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "VolumeTestSupport.hpp"
#include "volume/VolumeLoader.hpp"

using namespace slabcast::volume;
using namespace slabcast::volume::test;
using slabcast::proto::ErrorCode;

TEST(VolumeLoader, MissingPathIsNotFoundNamingIt) {
    TempDir dir;
    for (const std::string name : {"nothing.nii", "nothing.nrrd", "nothing", "nothing.dcm"}) {
        auto v = loadVolume(dir / name);
        ASSERT_FALSE(v);
        EXPECT_EQ(v.error().code, ErrorCode::NotFound);
        EXPECT_NE(v.error().message.find(dir / name), std::string::npos) << v.error().message;
    }
}

TEST(VolumeLoader, UnknownFileTypeIsUnsupportedNamingIt) {
    TempDir dir;
    std::ofstream(dir / "volume.xyz") << "some bytes that are not a volume";
    auto v = loadVolume(dir / "volume.xyz");
    ASSERT_FALSE(v);
    EXPECT_EQ(v.error().code, ErrorCode::Unsupported);
    EXPECT_NE(v.error().message.find(dir / "volume.xyz"), std::string::npos) << v.error().message;
    EXPECT_NE(v.error().message.find(".nii"), std::string::npos) << v.error().message;
}

TEST(VolumeLoader, GarbageWithAKnownExtensionIsAnError) {
    TempDir dir;
    for (const std::string name : {"bad.nii", "bad.nii.gz", "bad.nrrd", "bad.nhdr", "bad.dcm"}) {
        std::ofstream(dir / name) << "definitely not a " << name
                                  << " file, but long enough to be read as one......"
                                  << std::string(400, 'x');
        auto v = loadVolume(dir / name);
        ASSERT_FALSE(v) << name;
        EXPECT_NE(v.error().message.find(dir / name), std::string::npos) << v.error().message;
    }
}
