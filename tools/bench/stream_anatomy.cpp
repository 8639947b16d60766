// Copyright meshres developers. MIT licence.
// Where a stream's bytes go: per level span, the record count by type and
// the stored (zstd) bytes of each section, in bits per finest vertex. Used
// to decide what to compress better (stream/FORMAT.md names the sections).
//
//   stream_anatomy S.mrs

#include "stream/bits.h"
#include "stream/container.h"
#include "stream/format.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

using namespace meshres::stream;
using namespace meshres::stream::detail;

namespace {

// What an ideal order-0 coder of the bytes would take: the bound zstd's
// Huffman literals approach, without its table costs.
double order0_bits(const std::string& s)
{
    std::uint64_t n[256] = {};
    for (unsigned char c : s)
        ++n[c];
    double bits = 0;
    for (std::uint64_t k : n)
        if (k)
            bits -= double(k) * std::log2(double(k) / double(s.size()));
    return bits;
}

} // namespace

int main(int argc, char** argv)
{
    if (argc != 2)
    {
        std::fprintf(stderr, "usage: stream_anatomy S.mrs\n");
        return 2;
    }
    std::ifstream f(argv[1], std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const auto* p = reinterpret_cast<const std::uint8_t*>(bytes.data());
    FileHeader fh;
    std::string why;
    if (bytes.size() < kFileHeaderSize || !parse_file_header(p, fh, why))
    {
        std::fprintf(stderr, "%s: %s\n", argv[1], why.c_str());
        return 1;
    }
    static const char* names[] = {"types", "centers", "wingL", "wingR", "ring", "newpos", "keptpos", "movepos", "normal", "raw"};
    static const char* base_names[] = {"gates", "refs", "pos", "raw"};
    struct Span
    {
        std::uint64_t records = 0, by_type[5] = {0, 0, 0, 0, 0}, stored[kRefinementSections] = {}, raw[kRefinementSections] = {};
        std::uint64_t headers = 0;
        double entropy_bits[kRefinementSections] = {}; // order-0 entropy of each section's bytes, per block
        std::uint64_t low_bits[kRefinementSections] = {}; // raw bits that belong to each bucket section
    };
    std::map<int, Span> spans;
    const bool split_modes = (fh.flags & kFlagSplitModes) != 0;
    std::uint64_t finest_vertices = 0, base_bytes[kBaseSections] = {};
    std::vector<std::string> sec;
    for (const BlockView& block : block_views(bytes))
    {
        const BlockHeader& bh = block.header;
        const std::uint8_t* payload = block.payload();
        const std::size_t off = block.offset;
        const unsigned count = section_count(bh.kind);
        SectionTable table;
        if (!read_section_table(payload, bh.stored_size, bh.raw_size, bh.kind, table, why))
        {
            std::fprintf(stderr, "%s: block at byte %zu: %s\n", argv[1], off, why.c_str());
            return 1;
        }
        const std::uint32_t* stored = table.stored;
        const std::uint32_t* raw = table.raw;
        finest_vertices = bh.vertices;
        if (bh.kind == BlockKind::base)
            for (unsigned s = 0; s < count; ++s)
                base_bytes[s] += stored[s];
        else
        {
            Span& sp = spans[bh.level == kInputLevel ? -1 : int(bh.level)];
            sp.headers += bh.header_size + table.table_bytes;
            sp.records += bh.items;
            for (unsigned s = 0; s < count; ++s)
            {
                sp.stored[s] += stored[s];
                sp.raw[s] += raw[s];
            }
            if (unpack_sections(payload, bh.stored_size, bh.raw_size, bh.kind, sec, why))
            {
                for (unsigned char c : sec[kSecTypes])
                    if ((c & 0x7f) <= 4)
                        ++sp.by_type[c & 0x7f];
                for (unsigned s = 0; s < count; ++s)
                    sp.entropy_bits[s] += order0_bits(sec[s]);
                // A bucket byte t stands for bucket_raw_bits(t) raw bits (stream/FORMAT.md).
                // The kept-vertex section also holds mode bytes when splits
                // carry modes, so it is attributed only without them.
                for (const unsigned s : {unsigned(kSecCenters), unsigned(kSecNewPos), unsigned(kSecKeptPos),
                                         unsigned(kSecMovePos), unsigned(kSecAlongNormal)})
                    if (s != kSecKeptPos || !split_modes)
                        for (unsigned char c : sec[s])
                            sp.low_bits[s] += bucket_raw_bits(c);
            }
        }
    }
    const double v = double(finest_vertices);
    auto b = [&](double x) { return 8.0 * x / v; };
    std::printf("%s: %zu bytes, %.1f bits per finest vertex (%llu vertices)\n", argv[1], bytes.size(),
                b(double(bytes.size())), (unsigned long long)finest_vertices);
    std::printf("base:");
    for (unsigned s = 0; s < kBaseSections; ++s)
        std::printf(" %s %.2f", base_names[s], b(double(base_bytes[s])));
    std::printf("\n");
    for (auto it = spans.rbegin(); it != spans.rend(); ++it)
    {
        const Span& sp = it->second;
        std::printf("span to level %2d: records %8llu (split %llu collapse %llu flip %llu move %llu) = %.2f per finest v; hdr %.2f\n",
                    it->first, (unsigned long long)sp.records, (unsigned long long)sp.by_type[1],
                    (unsigned long long)sp.by_type[2], (unsigned long long)sp.by_type[3],
                    (unsigned long long)sp.by_type[4], double(sp.records) / v, b(double(sp.headers)));
        std::printf("   bits/finest v:");
        double tot = 0;
        for (unsigned s = 0; s < kRefinementSections; ++s)
        {
            std::printf(" %s %.2f", names[s], b(double(sp.stored[s])));
            tot += b(double(sp.stored[s]));
        }
        std::printf(" | total %.2f\n   bits/record  :", tot);
        for (unsigned s = 0; s < kRefinementSections; ++s)
            std::printf(" %s %.2f(%.2f raw)", names[s], 8.0 * double(sp.stored[s]) / double(sp.records),
                        8.0 * double(sp.raw[s]) / double(sp.records));
        std::printf("\n   order-0 bits/record:");
        for (unsigned s = 0; s < kRefinementSections; ++s)
            std::printf(" %s %.2f", names[s], sp.entropy_bits[s] / double(sp.records));
        // Each bucket field with its low bits, which the raw section stores.
        std::printf("\n   with raw bits, per record:");
        std::uint64_t attributed = 0;
        for (const unsigned s : {unsigned(kSecCenters), unsigned(kSecNewPos), unsigned(kSecKeptPos),
                                 unsigned(kSecMovePos), unsigned(kSecAlongNormal)})
        {
            if (s == kSecKeptPos && split_modes)
                continue;
            attributed += sp.low_bits[s];
            std::printf(" %s %.2f", names[s], (8.0 * double(sp.stored[s]) + double(sp.low_bits[s])) / double(sp.records));
        }
        std::printf(" | raw left %.2f\n",
                    (8.0 * double(sp.stored[kSecRawBits]) - double(attributed)) / double(sp.records));
    }
}
