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
        expectLoadError(dir / name, ErrorCode::NotFound, {dir / name});
    }
}

TEST(VolumeLoader, UnknownFileTypeIsUnsupportedNamingIt) {
    TempDir dir;
    std::ofstream(dir / "volume.xyz") << "some bytes that are not a volume";
    expectLoadError(dir / "volume.xyz", ErrorCode::Unsupported, {dir / "volume.xyz", ".nii"});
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
