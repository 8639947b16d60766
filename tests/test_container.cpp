// The container layer (stream/container.h): block headers of varints that
// round-trip at their extremes and tell a header cut short from one that is
// not a header; and the format's section dictionaries (stream/FORMAT.md,
// "Section dictionaries"): present and well formed, chosen only where they
// make a frame smaller, measured smaller on a bundled mesh they were not
// trained on, and a forged dictionary mask is refused.

#include "core/hierarchy/hierarchy.h"
#include "core/io/mesh_io.h"
#include "core/repair.h"
#include "stream/container.h"
#include "stream/format.h"
#include "stream/section_dictionaries.h"
#include "stream/stream.h"
#include "tests/test_data.h"

#define ZSTD_STATIC_LINKING_ONLY
#include <zdict.h>
#include <zstd.h>

#include <doctest/doctest.h>

#include <random>
#include <string>
#include <vector>

using namespace meshres;
using namespace meshres::stream;
using namespace meshres::stream::detail;

namespace {

// zstd's frame of `raw` without a dictionary, with the writer's parameters.
std::size_t frame_without_dictionary(const std::string& raw)
{
    ZSTD_CCtx* c = ZSTD_createCCtx();
    REQUIRE(c);
    ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, stream::WriteOptions{}.zstd_level);
    ZSTD_CCtx_setParameter(c, ZSTD_c_format, ZSTD_f_zstd1_magicless);
    ZSTD_CCtx_setParameter(c, ZSTD_c_contentSizeFlag, 0);
    ZSTD_CCtx_setParameter(c, ZSTD_c_checksumFlag, 0);
    ZSTD_CCtx_setParameter(c, ZSTD_c_dictIDFlag, 0);
    std::string out(ZSTD_compressBound(raw.size()), '\0');
    const std::size_t n = ZSTD_compress2(c, out.data(), out.size(), raw.data(), raw.size());
    ZSTD_freeCCtx(c);
    REQUIRE(!ZSTD_isError(n));
    return n;
}

// The 14-bit levels of the bundled fandisk, as `meshres build --quantize 14
// --stop-at-level-0` writes them.
const std::string& fandisk_levels()
{
    static const std::string s = [] {
        IndexedMesh m = read_mesh(test::samples_dir() / "fandisk.off");
        repair(m);
        HierarchyOptions o = relative_hierarchy_options(m, 0.001, 4);
        o.measure_hausdorff = false;
        stream::WriteOptions w;
        w.quantize_bits = 14;
        w.down_to_input = false;
        return encode(build_hierarchy(m, o), w);
    }();
    return s;
}

} // namespace

TEST_SUITE("stream")
{
    TEST_CASE("block headers: extremes round-trip; cut short is incomplete, never invalid; forged fields are refused")
    {
        const std::string payload = "payload bytes";
        std::vector<BlockHeader> cases;
        for (const std::uint16_t level : {std::uint16_t(0), std::uint16_t(3), std::uint16_t(65534), kInputLevel})
            for (const std::uint32_t big : {0u, 127u, 128u, 0xffffffffu})
            {
                BlockHeader r;
                r.kind = BlockKind::refinement;
                r.flags = level % 2 ? kBlockEndsLevel : 0;
                r.level = level;
                r.raw_size = big;
                r.items = big;
                r.vertices = big / 3;
                r.faces = big;
                r.resolution = 0.25f;
                r.error = 1e-3f;
                cases.push_back(r);
                BlockHeader b = r;
                b.kind = BlockKind::base;
                b.items = b.vertices;
                b.items2 = b.faces;
                cases.push_back(b);
            }
        std::size_t longest = 0;
        for (const BlockHeader& h : cases)
        {
            const std::string s = serialize_block(h, payload);
            const auto* p = reinterpret_cast<const std::uint8_t*>(s.data());
            BlockHeader got;
            std::string why;
            REQUIRE(parse_block_header(p, s.size(), got, why) == HeaderStatus::ok);
            CHECK(got.header_size + payload.size() == s.size());
            CHECK(got.header_size <= kMaxBlockHeaderSize);
            longest = std::max<std::size_t>(longest, got.header_size);
            BlockHeader want = h; // every field back, and where the payload starts
            want.stored_size = std::uint32_t(payload.size());
            want.header_size = std::uint32_t(s.size() - payload.size());
            CHECK(got == want);
            CHECK(block_checksum_ok(p, got));
            // Every prefix shorter than the header: wait for more bytes.
            for (std::size_t n = 0; n < got.header_size; ++n)
            {
                BlockHeader part;
                CHECK(parse_block_header(p, n, part, why) == HeaderStatus::incomplete);
            }
            // Any single bit flipped: the checksum no longer agrees, or the
            // header is not one.
            for (std::size_t bit = 0; bit < 8 * got.header_size; ++bit)
            {
                std::string bad = s;
                bad[bit / 8] = char(bad[bit / 8] ^ (1 << (bit % 8)));
                BlockHeader other;
                const auto* q = reinterpret_cast<const std::uint8_t*>(bad.data());
                const HeaderStatus st = parse_block_header(q, bad.size(), other, why);
                CHECK((st != HeaderStatus::ok || std::uint64_t(other.header_size) + other.stored_size > bad.size() ||
                       !block_checksum_ok(q, other)));
            }
        }
        CHECK(longest == kMaxBlockHeaderSize - 4); // level 65534 and 32-bit counts; the payload size takes 1 byte, not 5
        // Not a header: a bad tag, or varints past the longest header or above 32 bits.
        std::string why;
        BlockHeader h;
        const std::uint8_t bad_tag[kMaxBlockHeaderSize] = {0x42};
        CHECK(parse_block_header(bad_tag, sizeof bad_tag, h, why) == HeaderStatus::invalid);
        CHECK(why.find("tag") != std::string::npos);
        std::uint8_t endless[kMaxBlockHeaderSize];
        std::fill(std::begin(endless), std::end(endless), std::uint8_t(0xff));
        endless[0] = kBlockTag | 2;
        CHECK(parse_block_header(endless, sizeof endless, h, why) == HeaderStatus::invalid);
        CHECK(parse_block_header(endless, sizeof endless - 1, h, why) == HeaderStatus::incomplete);
        const std::uint8_t wide[kMaxBlockHeaderSize] = {kBlockTag | 2, 1, 0x80, 0x80, 0x80, 0x80, 0x10}; // 2^32
        CHECK(parse_block_header(wide, sizeof wide, h, why) == HeaderStatus::invalid);
        CHECK(why.find("range") != std::string::npos);
        const std::uint8_t level_65536[kMaxBlockHeaderSize] = {kBlockTag | 2, 0x80, 0x80, 0x04};
        CHECK(parse_block_header(level_65536, sizeof level_65536, h, why) == HeaderStatus::invalid);
        // A base block stores its counts once: they must be the state's after it.
        BlockHeader base;
        base.kind = BlockKind::base;
        base.items = 3;
        base.vertices = 4;
        CHECK_THROWS_AS(serialize_block(base, payload), std::logic_error);
    }

    TEST_CASE("section dictionaries: one per section of each block kind, with its fixed ID")
    {
        for (const BlockKind kind : {BlockKind::base, BlockKind::refinement})
            for (unsigned i = 0; i < section_count(kind); ++i)
            {
                CAPTURE(int(kind));
                CAPTURE(i);
                const auto d = section_dictionary(kind, i);
                REQUIRE(!d.empty());
                CHECK(d.size() < 1024); // entropy tables and 8 bytes of content
                CHECK(ZDICT_getDictID(d.data(), d.size()) == 0x6d720000u + 16u * unsigned(kind) + i);
                ZSTD_DDict* dd = ZSTD_createDDict(d.data(), d.size());
                CHECK(dd != nullptr);
                ZSTD_freeDDict(dd);
            }
        CHECK(section_dictionary(BlockKind::base, kBaseSections).empty());
        CHECK(section_dictionary(BlockKind::refinement, kRefinementSections).empty());
    }

    TEST_CASE("dictionaries: each frame the smaller of with and without, a bundled mesh's stream smaller")
    {
        const std::string& s = fandisk_levels();
        std::size_t stored = 0, without = 0, frames = 0, with_dictionary = 0;
        std::string why;
        std::vector<std::string> sec;
        for (const BlockView& b : block_views(s))
        {
            SectionTable t;
            REQUIRE(read_section_table(b.payload(), b.header.stored_size, b.header.raw_size, b.header.kind, t, why));
            REQUIRE(unpack_sections(b.payload(), b.header.stored_size, b.header.raw_size, b.header.kind, sec, why));
            for (unsigned i = 0; i < t.count; ++i)
            {
                if (sec[i].empty())
                    continue;
                const std::size_t alone = std::min(sec[i].size(), frame_without_dictionary(sec[i]));
                CAPTURE(i);
                CHECK(t.stored[i] <= alone);
                CHECK(t.dictionary[i] == (t.stored[i] < alone)); // a mask bit only where it pays
                stored += t.stored[i];
                without += alone;
                frames += t.stored[i] < t.raw[i];
                with_dictionary += t.dictionary[i];
            }
            // The same sections pack to the same bytes.
            std::uint32_t raw = 0;
            const std::string again = pack_sections(b.header.kind, sec, stream::WriteOptions{}.zstd_level, raw);
            CHECK(raw == b.header.raw_size);
            CHECK(again == std::string(reinterpret_cast<const char*>(b.payload()), b.header.stored_size));
        }
        MESSAGE("fandisk, 14-bit levels: sections " << stored << " bytes, " << without << " without dictionaries; "
                                                    << with_dictionary << " of " << frames << " frames use one");
        // Measured: 12,632 against 12,807 bytes (1.4%); 21 of 30 frames.
        CHECK(double(stored) < 0.995 * double(without));
        CHECK(2 * with_dictionary > frames);
    }

    TEST_CASE("dictionary masks: a forged bit is refused, never decoded into other bytes")
    {
        // The first refinement block's sections, with the new positions
        // replaced by random bytes (stored as they are) and no left wings.
        std::mt19937 rng(7);
        const std::vector<BlockView> blocks = block_views(fandisk_levels());
        REQUIRE(blocks.size() > 1);
        std::vector<std::string> sec;
        std::string why;
        REQUIRE(unpack_sections(blocks[1].payload(), blocks[1].header.stored_size, blocks[1].header.raw_size,
                                BlockKind::refinement, sec, why));
        for (char& c : sec[kSecNewPos])
            c = char(rng());
        sec[kSecWingLeft].clear();
        std::uint32_t raw = 0;
        const std::string good = pack_sections(BlockKind::refinement, sec, 19, raw);
        const auto* gp = reinterpret_cast<const std::uint8_t*>(good.data());
        SectionTable t;
        REQUIRE(read_section_table(gp, std::uint32_t(good.size()), raw, BlockKind::refinement, t, why));
        REQUIRE(t.dictionary[kSecTypes]);
        REQUIRE(!t.dictionary[kSecNewPos]);
        REQUIRE(t.stored[kSecNewPos] == t.raw[kSecNewPos]);
        std::vector<std::string> out;
        REQUIRE(unpack_sections(gp, std::uint32_t(good.size()), raw, BlockKind::refinement, out, why));
        CHECK(out == sec);
        auto forged = [&](unsigned bit) {
            std::string bad = good;
            bad[1 + bit / 8] = char(bad[1 + bit / 8] ^ (1 << (bit % 8)));
            return bad;
        };
        auto refused = [&](const std::string& bad) {
            std::vector<std::string> o;
            std::string reason;
            const bool ok = unpack_sections(reinterpret_cast<const std::uint8_t*>(bad.data()),
                                            std::uint32_t(bad.size()), raw, BlockKind::refinement, o, reason);
            CHECK((ok ? o == sec : !reason.empty())); // never other bytes than the writer's
            return !ok;
        };
        CHECK(refused(forged(kSecNewPos)));   // a section stored as it is
        CHECK(refused(forged(kSecWingLeft))); // an empty section
        for (unsigned bit = kRefinementSections; bit < 16; ++bit)
            CHECK(refused(forged(bit))); // a section the block does not have
        // The dictionary's frame decoded without it: zstd finds the tables missing.
        CHECK(refused(forged(kSecTypes)));
        // A base block has 4 sections: its mask is one byte, and bits 4-7 are refused.
        std::vector<std::string> base(kBaseSections);
        REQUIRE(unpack_sections(blocks[0].payload(), blocks[0].header.stored_size, blocks[0].header.raw_size,
                                BlockKind::base, base, why));
        const std::string b = pack_sections(BlockKind::base, base, 19, raw);
        REQUIRE(read_section_table(reinterpret_cast<const std::uint8_t*>(b.data()), std::uint32_t(b.size()), raw,
                                   BlockKind::base, t, why));
        std::string bad = b;
        bad[1] = char(bad[1] | 0x10);
        CHECK(!read_section_table(reinterpret_cast<const std::uint8_t*>(bad.data()), std::uint32_t(bad.size()), raw,
                                  BlockKind::base, t, why));
        CHECK(why.find("mask") != std::string::npos);
        // The wrong section count for the kind is the writer's bug.
        CHECK_THROWS_AS(pack_sections(BlockKind::base, sec, 19, raw), std::logic_error);
    }
}
