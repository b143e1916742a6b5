#include "volume/DicomFileCheck.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string_view>
#include <system_error>
#include <vector>

#include <zlib.h>

namespace slabcast::volume {

namespace {

using Kind = DicomFileVerdict::Kind;

constexpr std::uint64_t PREAMBLE = 128;
constexpr std::uint32_t UNDEFINED = 0xffffffffu;
constexpr int MAX_DEPTH = 32;
constexpr std::string_view MEDIA_STORAGE_DIRECTORY = "1.2.840.10008.1.3.10";
constexpr std::string_view IMPLICIT_LITTLE = "1.2.840.10008.1.2";
constexpr std::string_view EXPLICIT_BIG = "1.2.840.10008.1.2.2";
constexpr std::string_view DEFLATED = "1.2.840.10008.1.2.1.99";

std::string tagText(std::uint16_t group, std::uint16_t element) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "(%04x,%04x)", group, element);
    return buf;
}

// The VRs GDCM 3.0 knows (the standard's, less the 64-bit SV/UV); its parser trips over others.
bool isKnownVr(const char* vr) {
    constexpr std::array<std::string_view, 32> KNOWN{
        "AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD", "IS", "LO", "LT", "OB", "OD", "OF", "OL",
        "OV", "OW", "PN", "SH", "SL", "SQ", "SS", "ST", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT"};
    return std::find(KNOWN.begin(), KNOWN.end(), std::string_view(vr, 2)) != KNOWN.end();
}

// Explicit VRs whose length field is 4 bytes after 2 reserved ones.
bool hasLongLength(const char* vr) {
    constexpr std::array<std::string_view, 11> LONG{"OB", "OW", "OF", "SQ", "UT", "UN",
                                                    "UC", "UR", "OD", "OL", "OV"};
    return std::find(LONG.begin(), LONG.end(), std::string_view(vr, 2)) != LONG.end();
}

class Walker {
  public:
    Walker(const std::filesystem::path& file, std::uint64_t size)
        : mIn(file, std::ios::binary), mSize(size) {}

    DicomFileVerdict run();

  private:
    struct Header {
        std::uint16_t group = 0;
        std::uint16_t element = 0;
        char vr[2] = {0, 0};
        std::uint32_t length = 0;
        std::uint64_t headerBytes = 0;
    };

    bool read(std::uint64_t offset, unsigned char* out, std::size_t n) {
        if (offset + n > mSize) {
            return false;
        }
        mIn.clear();
        mIn.seekg(static_cast<std::streamoff>(offset));
        mIn.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
        return static_cast<bool>(mIn);
    }
    std::uint16_t u16(const unsigned char* p, bool little) const {
        return little ? static_cast<std::uint16_t>(p[0] | (p[1] << 8))
                      : static_cast<std::uint16_t>((p[0] << 8) | p[1]);
    }
    std::uint32_t u32(const unsigned char* p, bool little) const {
        const std::uint32_t a = u16(p, little);
        const std::uint32_t b = u16(p + 2, little);
        return little ? a | (b << 16) : (a << 16) | b;
    }

    // Reads the element header at p; an empty string when it is complete.
    std::string readHeader(std::uint64_t p, bool explicitVr, bool little, Header& h);
    // Walks elements from p until end (defined length) or an item delimiter (undefined length).
    std::string walkDataSet(std::uint64_t& p, std::uint64_t end, bool untilDelimiter, int depth);
    // Walks the items of an undefined-length sequence (or encapsulated pixel data) starting at p.
    std::string walkItems(std::uint64_t& p, bool fragments, int depth);
    bool deflateStreamComplete(std::uint64_t from);
    std::string truncated(const std::string& where) const {
        return "cut short: the file ends (at " + std::to_string(mSize) + " bytes) inside " + where;
    }

    std::ifstream mIn;
    std::uint64_t mSize;
    bool mExplicit = true;
    bool mLittle = true;
};

std::string Walker::readHeader(std::uint64_t p, bool explicitVr, bool little, Header& h) {
    unsigned char b[12];
    if (!read(p, b, 8)) {
        return truncated("an element header at byte " + std::to_string(p));
    }
    h.group = u16(b, little);
    h.element = u16(b + 2, little);
    // Items and delimiters are always tag + 4-byte length.
    if (!explicitVr || h.group == 0xfffe) {
        h.vr[0] = h.vr[1] = 0;
        h.length = u32(b + 4, little);
        h.headerBytes = 8;
        return {};
    }
    h.vr[0] = static_cast<char>(b[4]);
    h.vr[1] = static_cast<char>(b[5]);
    if (!isKnownVr(h.vr)) {
        return "malformed: element " + tagText(h.group, h.element) + " at byte " + std::to_string(p) +
               " has no VR";
    }
    if (hasLongLength(h.vr)) {
        if (!read(p, b, 12)) {
            return truncated("the header of " + tagText(h.group, h.element));
        }
        h.length = u32(b + 8, little);
        h.headerBytes = 12;
    } else {
        h.length = u16(b + 6, little);
        h.headerBytes = 8;
    }
    return {};
}

std::string Walker::walkItems(std::uint64_t& p, bool fragments, int depth) {
    for (;;) {
        Header h;
        if (std::string e = readHeader(p, false, mLittle, h); !e.empty()) {
            return e;
        }
        p += h.headerBytes;
        if (h.group == 0xfffe && h.element == 0xe0dd) {
            return {};  // sequence delimiter
        }
        if (h.group != 0xfffe || h.element != 0xe000) {
            return "malformed: " + tagText(h.group, h.element) + " where a sequence item was expected";
        }
        if (h.length == UNDEFINED && !fragments) {
            if (std::string e = walkDataSet(p, mSize, true, depth + 1); !e.empty()) {
                return e;
            }
            continue;
        }
        if (h.length == UNDEFINED || p + h.length > mSize) {
            return truncated(fragments ? "an encapsulated Pixel Data fragment" : "a sequence item");
        }
        p += h.length;
    }
}

std::string Walker::walkDataSet(std::uint64_t& p, std::uint64_t end, bool untilDelimiter, int depth) {
    if (depth > MAX_DEPTH) {
        return "malformed: sequences nested more than " + std::to_string(MAX_DEPTH) + " deep";
    }
    while (p < end) {
        Header h;
        if (std::string e = readHeader(p, mExplicit, mLittle, h); !e.empty()) {
            return e;
        }
        p += h.headerBytes;
        if (h.group == 0xfffe && h.element == 0xe00d) {
            if (untilDelimiter) {
                return {};
            }
            continue;  // a stray item delimiter; GDCM tolerates it
        }
        const bool pixelData = h.group == 0x7fe0 && h.element == 0x0010 && depth == 0;
        if (h.length == UNDEFINED) {
            const bool sequence =
                !mExplicit || std::string_view(h.vr, 2) == "SQ" || std::string_view(h.vr, 2) == "UN";
            if (!pixelData && !sequence) {
                return "malformed: " + tagText(h.group, h.element) + " has an undefined length";
            }
            // An undefined-length UN is a sequence whose items are encoded implicit VR (PS3.5 6.2.2).
            const bool wasExplicit = mExplicit;
            mExplicit = mExplicit && std::string_view(h.vr, 2) != "UN";
            std::string e = walkItems(p, pixelData, depth);
            mExplicit = wasExplicit;
            if (!e.empty()) {
                return e;
            }
            continue;
        }
        if (p + h.length > mSize) {
            if (pixelData) {
                return "pixel data cut short: the file ends " + std::to_string(p + h.length - mSize) +
                       " bytes before the end of Pixel Data (7fe0,0010)";
            }
            return truncated(tagText(h.group, h.element));
        }
        p += h.length;
    }
    if (untilDelimiter) {
        return truncated("a sequence item (no item delimiter)");
    }
    return {};
}

bool Walker::deflateStreamComplete(std::uint64_t from) {
    z_stream z{};
    if (inflateInit2(&z, -MAX_WBITS) != Z_OK) {
        return false;
    }
    std::vector<unsigned char> in(64 * 1024);
    std::vector<unsigned char> out(256 * 1024);
    int rc = Z_OK;
    for (std::uint64_t p = from; rc == Z_OK && p < mSize;) {
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(in.size(), mSize - p));
        if (!read(p, in.data(), n)) {
            break;
        }
        p += n;
        z.next_in = in.data();
        z.avail_in = static_cast<uInt>(n);
        do {
            z.next_out = out.data();
            z.avail_out = static_cast<uInt>(out.size());
            rc = inflate(&z, Z_NO_FLUSH);
        } while (rc == Z_OK && z.avail_in > 0);
    }
    inflateEnd(&z);
    return rc == Z_STREAM_END;
}

DicomFileVerdict Walker::run() {
    unsigned char b[PREAMBLE + 4];
    std::uint64_t p = 0;
    std::string transferSyntax;
    if (read(0, b, sizeof b) && std::string_view(reinterpret_cast<char*>(b + PREAMBLE), 4) == "DICM") {
        // The file meta group: always explicit little endian.
        p = PREAMBLE + 4;
        std::uint64_t groupLengthEnd = 0;
        for (;;) {
            unsigned char t[2];
            if (!read(p, t, 2) || u16(t, true) != 0x0002) {
                break;
            }
            Header h;
            if (std::string e = readHeader(p, true, true, h); !e.empty()) {
                return {Kind::Broken, e};
            }
            const std::uint64_t value = p + h.headerBytes;
            if (h.length == UNDEFINED || value + h.length > mSize) {
                return {Kind::Broken, truncated("the file meta group")};
            }
            if (h.element == 0x0000 && h.length == 4) {
                unsigned char v[4];
                read(value, v, 4);
                groupLengthEnd = value + h.length + u32(v, true);
            }
            if (h.element == 0x0002 || h.element == 0x0010) {
                std::string uid(h.length, '\0');
                read(value, reinterpret_cast<unsigned char*>(uid.data()), h.length);
                uid.erase(uid.find_last_not_of(std::string(" \0", 2)) + 1);
                if (h.element == 0x0002 && uid == MEDIA_STORAGE_DIRECTORY) {
                    return {Kind::NotDicom, "a DICOMDIR (an index of other files), not an image"};
                }
                if (h.element == 0x0010) {
                    transferSyntax = uid;
                }
            }
            p = value + h.length;
        }
        if (groupLengthEnd != 0 && groupLengthEnd != p) {
            return {Kind::Broken,
                    "malformed: the file meta group length (0002,0000) disagrees with the group"};
        }
        // GDCM asserts on a Part 10 file with no data set at all.
        if (p >= mSize) {
            return {Kind::Broken, "cut short: no data set after the file meta group"};
        }
        if (transferSyntax == DEFLATED) {
            // The data set is raw-deflated: GDCM asserts on a cut-short stream, so it must inflate to
            // its end here. (Its elements are not walked: a complete stream holds a whole data set.)
            if (!deflateStreamComplete(p)) {
                return {Kind::Broken, "cut short: the deflated data set does not inflate to its end"};
            }
            return {};
        }
        mExplicit = transferSyntax != IMPLICIT_LITTLE;
        mLittle = transferSyntax != EXPLICIT_BIG;
        // Like GDCM, believe the data set over the meta group (or its missing transfer syntax): some
        // writers declare explicit VR and write implicit.
        unsigned char first[6];
        if (mExplicit && read(p, first, sizeof first) && u16(first, mLittle) != 0xfffe) {
            const char vr[2] = {static_cast<char>(first[4]), static_cast<char>(first[5])};
            mExplicit = isKnownVr(vr);
        }
    } else {
        // No Part 10 preamble: an old ACR-NEMA style data set starts straight with group 0008 (or
        // 0002), little or big endian. Anything else is not DICOM and never reaches GDCM.
        unsigned char h[6];
        if (!read(0, h, sizeof h)) {
            return {Kind::NotDicom, "not a DICOM file (too short)"};
        }
        const std::uint16_t groupLe = u16(h, true);
        const std::uint16_t groupBe = u16(h, false);
        if (groupLe != 0x0008 && groupLe != 0x0002 && groupBe != 0x0008) {
            return {Kind::NotDicom, "not a DICOM file (no DICM preamble)"};
        }
        mLittle = groupLe == 0x0008 || groupLe == 0x0002;
        mExplicit = h[4] >= 'A' && h[4] <= 'Z' && h[5] >= 'A' && h[5] <= 'Z';
    }
    if (std::string e = walkDataSet(p, mSize, false, 0); !e.empty()) {
        return {Kind::Broken, e};
    }
    return {};
}

}  // namespace

DicomFileVerdict checkDicomFile(const std::filesystem::path& file) {
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(file, ec);
    if (ec) {
        return {Kind::Broken, "cannot read the file: " + ec.message()};
    }
    Walker walker(file, size);
    return walker.run();  // a file that cannot be opened reads as too short: NotDicom
}

}  // namespace slabcast::volume
