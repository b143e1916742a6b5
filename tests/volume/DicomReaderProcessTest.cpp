// The DICOM child process (server/volume/DicomReaderProcess.hpp): corrupt files through the real
// reader never take the test process down and always give an error naming a file; a reader that
// crashes, hangs, exits early or sends garbage is an error naming the file it was on. The
// misbehaving readers are small shell scripts standing in for slabcast-dicom-reader; every other
// test runs the real one.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "TestDicomWriter.hpp"
#include "VolumeTestSupport.hpp"
#include "volume/DicomReaderProcess.hpp"
#include "volume/DicomReaderWire.hpp"
#include "volume/VolumeLoader.hpp"

using namespace slabcast::volume;
using namespace slabcast::volume::test;
using slabcast::proto::ErrorCode;

namespace {

const std::filesystem::path FILES = std::filesystem::path(SLABCAST_TEST_DATA_DIR) / "pydicom" / "test_files";

std::string readAll(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeAll(const std::string& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// A stand-in reader: a shell script that says it is reading FILE ('F' record), then runs `then`.
std::string fakeReader(const TempDir& dir, const std::string& file, const std::string& then) {
    const std::string script = dir / "fake-reader.sh";
    std::string record = "\\106";  // 'F', then the length as four octal-escaped bytes, then the path
    const auto n = static_cast<unsigned>(file.size());
    for (int b = 0; b < 4; ++b) {
        char oct[8];
        std::snprintf(oct, sizeof oct, "\\%03o", (n >> (8 * b)) & 0xffu);
        record += oct;
    }
    std::ofstream(script) << "#!/bin/sh\nprintf '" << record << "%s' '" << file << "'\n" << then << "\n";
    ::chmod(script.c_str(), 0755);
    return script;
}

// A small series in dir, and load options that read it with fakeReader(dir, file, then).
LoadOptions seriesWithFakeReader(const TempDir& dir, const std::string& file, const std::string& then) {
    writeDicomSeries(dir.path(), layOut(makeTruth({4, 4, 2}), {}));
    LoadOptions o;
    o.dicomReader = fakeReader(dir, file, then);
    return o;
}

// Byte offset of the pixel data element (7FE0,0010) in explicit little endian, or the file's size.
std::size_t pixelDataOffset(const std::string& bytes) {
    const std::string tag("\xe0\x7f\x10\x00", 4);
    const auto at = bytes.rfind(tag);
    return at == std::string::npos ? bytes.size() : at;
}

// Corrupts `count` random header bytes (before the pixel data, after the 128-byte preamble) of
// `good` and loads the result through the real reader `cases` times. Returns how many loads the
// child crashed on; every failure must name the file, and nothing may take this process down.
int corruptHeadersAndLoad(const std::string& good, int cases, unsigned seed, const TempDir& dir) {
    const std::size_t headerEnd = pixelDataOffset(good);
    EXPECT_GT(headerEnd, 140u);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<std::size_t> where(128, headerEnd - 1);
    std::uniform_int_distribution<int> byte(0, 255);
    std::uniform_int_distribution<int> howMany(1, 4);
    const std::string file = dir / "corrupt.dcm";
    int crashes = 0;
    int loaded = 0;
    for (int c = 0; c < cases; ++c) {
        std::string bytes = good;
        for (int n = howMany(rng); n > 0; --n) {
            bytes[where(rng)] = static_cast<char>(byte(rng));
        }
        writeAll(file, bytes);
        auto v = loadVolume(file);
        if (v) {
            ++loaded;
            EXPECT_EQ((*v)->hu.size(), (*v)->voxelCount());
            continue;
        }
        EXPECT_NE(v.error().message.find("corrupt.dcm"), std::string::npos)
            << "case " << c << ": " << v.error().message;
        if (v.error().message.find("crashed") != std::string::npos) {
            ++crashes;
            // SLABCAST_KEEP_CRASHES=DIR keeps each file that crashed the reader (the regression files
            // in tests/volume/data came from here).
            if (const char* keep = std::getenv("SLABCAST_KEEP_CRASHES"); keep != nullptr) {
                writeAll(
                    std::string(keep) + "/crash-" + std::to_string(seed) + "-" + std::to_string(c) + ".dcm",
                    bytes);
            }
        }
    }
    std::printf("%d corruptions: %d loaded, %d refused, of which %d crashed the reader\n", cases, loaded,
                cases - loaded, crashes);
    return crashes;
}

// The sweeps' size; SLABCAST_CORRUPTION_CASES lowers it where each child is slower (the sanitizer
// stages of CI).
int caseCount(int full) {
    const char* env = std::getenv("SLABCAST_CORRUPTION_CASES");
    return env != nullptr && std::atoi(env) > 0 ? std::min(full, std::atoi(env)) : full;
}

}  // namespace

TEST(DicomReaderProcess, FindsTheReader) {
    auto reader = findDicomReader({});
    ASSERT_TRUE(reader) << reader.error().message;
    EXPECT_NE(reader->find("slabcast-dicom-reader"), std::string::npos);
}

TEST(DicomReaderProcess, LoadsASeriesWithProgressAndWarningsFromTheChild) {
    TempDir dir;
    writeDicomSeries(dir.path(), layOut(makeTruth({6, 5, 4}), {}));
    std::ofstream(dir / "notes.txt") << "not DICOM\n";
    std::vector<std::string> warnings;
    int progress = 0;
    LoadOptions o = warningsInto(warnings);
    o.progress = [&](double, const std::string&) { ++progress; };
    auto v = loadVolume(dir.path().string(), o);
    ASSERT_TRUE(v) << v.error().message;
    const Volume truth = makeTruth({6, 5, 4});
    EXPECT_EQ((*v)->dims, truth.dims);
    EXPECT_EQ((*v)->hu, truth.hu);
    EXPECT_EQ(warnings.size(), 1u);
    EXPECT_GT(progress, 4);
}

TEST(DicomReaderProcess, AReaderThatCrashesIsAnErrorNamingItsFile) {
    TempDir dir;
    LoadOptions o = seriesWithFakeReader(dir, "/series/slice7.dcm", "kill -ABRT $$");
    auto v = loadVolume(dir.path().string(), o);
    ASSERT_FALSE(v);
    EXPECT_EQ(v.error().code, ErrorCode::CorruptData);
    EXPECT_EQ(v.error().message.rfind("/series/slice7.dcm: the DICOM reader crashed", 0), 0u)
        << v.error().message;
    EXPECT_NE(v.error().message.find("SIGABRT"), std::string::npos) << v.error().message;
}

TEST(DicomReaderProcess, AReaderThatHangsIsStoppedAtTheTimeLimit) {
    TempDir dir;
    LoadOptions o = seriesWithFakeReader(dir, "/series/slow.dcm", "exec sleep 60");
    o.dicomTimeLimitS = 0.5;
    const auto start = std::chrono::steady_clock::now();
    auto v = loadVolume(dir.path().string(), o);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_FALSE(v);
    EXPECT_EQ(v.error().code, ErrorCode::IoError);
    EXPECT_NE(v.error().message.find("/series/slow.dcm: the DICOM reader took longer"), std::string::npos)
        << v.error().message;
    EXPECT_LT(s, 10.0);
}

TEST(DicomReaderProcess, AReaderThatExitsWithoutAReplyIsAnError) {
    TempDir dir;
    LoadOptions o = seriesWithFakeReader(dir, "/series/a.dcm", "echo 'gdcm said no' >&2; exit 3");
    expectLoadError(dir.path().string(), ErrorCode::Internal,
                    {"/series/a.dcm: the DICOM reader exited (status 3) before it replied: gdcm said no"}, o);
}

TEST(DicomReaderProcess, GarbageFromTheReaderIsABadReply) {
    TempDir dir;
    LoadOptions o = seriesWithFakeReader(dir, "/series/b.dcm", "printf 'Zgarbage'");
    expectLoadError(dir.path().string(), ErrorCode::Internal,
                    {"/series/b.dcm: the DICOM reader sent a bad reply"}, o);
}

TEST(DicomReaderProcess, FallsBackToTheBuildTreesReader) {
    LoadOptions o;
    o.dicomReader = "/nonexistent/slabcast-dicom-reader";
    ::setenv("SLABCAST_DICOM_READER", "/nonexistent/too", 1);
    auto reader = findDicomReader(o);
    ::unsetenv("SLABCAST_DICOM_READER");
    ASSERT_TRUE(reader);  // the build tree's copy is the last resort
    EXPECT_NE(*reader, o.dicomReader);
}

TEST(DicomReplyParser, RefusesVolumesOverTheLimitBeforeAllocating) {
    DicomReplyParser p;
    std::string record("V", 1);
    const uint32_t length = 3 * 4 + 6 * 8 + 4;
    record.append(reinterpret_cast<const char*>(&length), 4);
    for (int32_t d : {65536, 65536, 2}) {
        record.append(reinterpret_cast<const char*>(&d), 4);
    }
    record.append(6 * 8 + 4, '\0');
    EXPECT_FALSE(p.feed(reinterpret_cast<const uint8_t*>(record.data()), record.size()));
    EXPECT_NE(p.problem().find("more than"), std::string::npos) << p.problem();
}

TEST(DicomReplyParser, AReplyCutShortOrRunningOnIsRefused) {
    Volume v = makeTruth({3, 2, 2});
    v.name = "n";
    TempDir dir;
    const std::string path = dir / "reply.bin";
    {
        std::FILE* f = std::fopen(path.c_str(), "wb");
        ASSERT_NE(f, nullptr);
        DicomReplyWriter(fileno(f)).volume(v);
        std::fclose(f);
    }
    const std::string reply = readAll(path);
    const auto* bytes = reinterpret_cast<const uint8_t*>(reply.data());
    {
        DicomReplyParser whole;
        ASSERT_TRUE(whole.feed(bytes, reply.size()));
        auto got = whole.finish();
        ASSERT_TRUE(got) << got.error().message;
        EXPECT_EQ((*got)->hu, v.hu);
        EXPECT_EQ((*got)->name, "n");
    }
    {
        DicomReplyParser byteByByte;
        for (std::size_t i = 0; i < reply.size(); ++i) {
            ASSERT_TRUE(byteByByte.feed(bytes + i, 1));
        }
        EXPECT_TRUE(byteByByte.finish());
    }
    {
        DicomReplyParser cut;
        ASSERT_TRUE(cut.feed(bytes, reply.size() - 1));
        auto got = cut.finish();
        ASSERT_FALSE(got);
        EXPECT_NE(got.error().message.find("voxels end after 23 of 24 bytes"), std::string::npos)
            << got.error().message;
    }
    {
        DicomReplyParser runOn;
        const std::string more = reply + "x";
        EXPECT_FALSE(runOn.feed(reinterpret_cast<const uint8_t*>(more.data()), more.size()));
        EXPECT_FALSE(runOn.finish());
    }
}

// Random header corruptions of a real CT slice, each through the real child process. Before the
// child, a few of these aborted the whole process inside GDCM (issue 11: 2 of 1,500).
TEST(DicomReaderProcess, FifteenHundredHeaderCorruptionsOfARealSliceNeverCrashTheCaller) {
    if (!std::filesystem::exists(FILES / "CT_small.dcm")) {
        GTEST_SKIP() << "no real DICOM test data in " << FILES;
    }
    TempDir dir;
    corruptHeadersAndLoad(readAll((FILES / "CT_small.dcm").string()), caseCount(1500), 11, dir);
}

TEST(DicomReaderProcess, HeaderCorruptionsOfASyntheticSliceNeverCrashTheCaller) {
    TempDir dir;
    const auto files = writeDicomSeries(dir.path(), layOut(makeTruth({8, 8, 1}), {}));
    corruptHeadersAndLoad(readAll(files[0]), caseCount(100), 7, dir);
}

// Two of the corruptions above, kept (tests/volume/data/README.md): each makes Debian's GDCM abort
// on an assertion. Through the child they are an error naming the file, quoting the assertion.
TEST(DicomReaderProcess, FilesThatAbortGdcmAreAnErrorNamingTheFile) {
    for (const char* name : {"gdcm-abort-1.dcm", "gdcm-abort-2.dcm"}) {
        const std::string file = std::string(SLABCAST_VOLUME_TEST_FILES) + "/" + name;
        auto v = loadVolume(file);
        ASSERT_FALSE(v) << name;
        EXPECT_EQ(v.error().code, ErrorCode::CorruptData);
        EXPECT_EQ(
            v.error().message.rfind(file + ": the DICOM reader crashed on this file (signal 6 (SIGABRT)", 0),
            0u)
            << v.error().message;
        EXPECT_NE(v.error().message.find("Assertion"), std::string::npos) << v.error().message;
    }
}

// The catalogue's case: a corrupt series among good ones. The good ones load, before and after it,
// in this process; the bad one's error names the file inside its folder.
TEST(DicomReaderProcess, ACorruptSeriesAmongGoodOnesFailsAloneNamingTheFile) {
    TempDir dir;
    const auto good1 = dir.path() / "good1";
    const auto bad = dir.path() / "bad";
    const auto good2 = dir.path() / "good2";
    for (const auto& d : {good1, bad, good2}) {
        std::filesystem::create_directory(d);
    }
    writeDicomSeries(good1, layOut(makeTruth({6, 5, 4}), {}));
    writeDicomSeries(good2, layOut(makeTruth({5, 4, 3}), {}));
    std::filesystem::copy_file(std::string(SLABCAST_VOLUME_TEST_FILES) + "/gdcm-abort-1.dcm",
                               bad / "slice0.dcm");
    auto first = loadVolume(good1.string());
    auto broken = loadVolume(bad.string());
    auto second = loadVolume(good2.string());
    ASSERT_TRUE(first) << first.error().message;
    ASSERT_TRUE(second) << second.error().message;
    EXPECT_EQ((*second)->dims, glm::ivec3(5, 4, 3));
    ASSERT_FALSE(broken);
    EXPECT_NE(broken.error().message.find((bad / "slice0.dcm").string() + ": the DICOM reader crashed"),
              std::string::npos)
        << broken.error().message;
}

// Found by fuzz_dicom_reply (corpus: claims-a-large-volume): a reply announcing the largest volume
// allowed used to allocate all 4 GiB at once, before a byte of it came.
TEST(DicomReplyParser, AnnouncedVoxelsCostNothingUntilTheyArrive) {
    std::string record("V", 1);
    const uint32_t length = 3 * 4 + 6 * 8 + 4;
    record.append(reinterpret_cast<const char*>(&length), 4);
    for (int32_t d : {1024, 1024, 2048}) {
        record.append(reinterpret_cast<const char*>(&d), 4);
    }
    for (double x : {1.0, 1.0, 1.0, 0.0, 0.0, 0.0}) {
        record.append(reinterpret_cast<const char*>(&x), 8);
    }
    record.append(4, '\0');
    record.append("\x18\xfc", 2);  // one voxel, -1000
    DicomReplyParser p;
    ASSERT_TRUE(p.feed(reinterpret_cast<const uint8_t*>(record.data()), record.size())) << p.problem();
    auto got = p.finish();
    ASSERT_FALSE(got);
    EXPECT_NE(got.error().message.find("voxels end after 2 of 4294967296 bytes"), std::string::npos)
        << got.error().message;
}
