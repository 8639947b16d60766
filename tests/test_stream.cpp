// The progressive stream: exact levels, the input at the end, deterministic
// bytes, usable prefixes, and no crash on any corruption.

#include "core/hierarchy/hierarchy.h"
#include "core/metrics/hausdorff.h"
#include "stream/format.h"
#include "stream/stream.h"
#include "tests/mesh_compare.h"
#include "tools/generators/generators.h"

#include <xxhash.h>

#include <doctest/doctest.h>

#include <cstring>
#include <random>
#include <string>

using namespace meshres;

namespace {

Hierarchy make_hierarchy(const IndexedMesh& m, unsigned levels)
{
    HierarchyOptions o;
    o.resolution = 2 * edge_length_stats(m).median;
    o.spread = 0.5 * o.resolution;
    o.max_shape_change = 0.002 * bbox_diagonal(m);
    o.max_levels = levels;
    o.measure_hausdorff = false;
    return build_hierarchy(m, o);
}

stream::Decoder decode(const std::string& bytes, std::size_t n, std::uint16_t stop = stream::kInputLevel)
{
    stream::Decoder d(stop);
    d.feed(bytes.data(), n);
    return d;
}

IndexedMesh sphere_mesh()
{
    gen::SphereOptions so;
    so.frequency = 20;
    so.unevenness = 3.0f;
    so.bump_amplitude = 0.1f;
    return gen::make_sphere(so);
}

} // namespace

TEST_SUITE("stream")
{
    TEST_CASE("every level and the input come back exactly")
    {
        gen::RangeImageOptions ro;
        ro.width = 72;
        ro.height = 54;
        for (const IndexedMesh& m : {sphere_mesh(), gen::make_range_image(ro)})
        {
            const Hierarchy h = make_hierarchy(m, 3);
            const std::string bytes = stream::encode(h);
            CHECK(bytes == stream::encode(h)); // deterministic
            const stream::Decoder full = decode(bytes, bytes.size());
            REQUIRE(full.error().empty());
            CHECK(full.complete());
            CHECK(test::canonical(full.mesh().to_indexed()) == test::canonical(m));
            for (std::size_t k = 0; k < h.levels.size(); ++k)
            {
                const stream::Decoder d = decode(bytes, bytes.size(), std::uint16_t(k));
                CAPTURE(k);
                REQUIRE(d.error().empty());
                CHECK(d.blocks().back().level == k);
                CHECK(test::canonical(d.mesh().to_indexed()) == test::canonical(extract_level(h, k)));
                CHECK(d.blocks().back().faces == h.levels[k].faces);
            }
            MESSAGE("stream: " << bytes.size() << " bytes, " << full.blocks().size() << " blocks, "
                               << full.records_applied() << " records, "
                               << 8.0 * double(bytes.size()) / double(m.n_vertices()) << " bits per input vertex");
        }
    }

    TEST_CASE("prefixes decode to states the full stream passes through, further as they grow")
    {
        const IndexedMesh m = sphere_mesh();
        const Hierarchy h = make_hierarchy(m, 3);
        stream::WriteOptions wo;
        wo.records_per_block = 256;
        const std::string bytes = stream::encode(h, wo);
        // States after each block of the full decode.
        std::vector<std::vector<test::CanonicalTriangle>> states;
        {
            stream::Decoder d;
            for (std::size_t i = 0; i < bytes.size(); i += 97)
            {
                const std::size_t before = d.blocks().size();
                d.feed(bytes.data() + i, std::min<std::size_t>(97, bytes.size() - i));
                if (d.blocks().size() > before)
                    states.push_back(test::canonical(d.mesh().to_indexed())); // one or more blocks applied
            }
            REQUIRE(d.complete());
        }
        const std::size_t base_end = stream::kFileHeaderSize + decode(bytes, bytes.size()).blocks().front().size;
        std::mt19937_64 rng(7);
        std::size_t last_blocks = 0;
        std::vector<std::size_t> lengths;
        for (int i = 0; i < 200; ++i)
            lengths.push_back(base_end + rng() % (bytes.size() - base_end + 1));
        std::sort(lengths.begin(), lengths.end());
        for (const std::size_t n : lengths)
        {
            const stream::Decoder d = decode(bytes, n);
            REQUIRE(d.has_mesh());
            CHECK(d.error().empty());
            CHECK(d.mesh().is_valid());
            CHECK(d.blocks().size() >= last_blocks);
            last_blocks = d.blocks().size();
            const auto c = test::canonical(d.mesh().to_indexed());
            CHECK(std::find(states.begin(), states.end(), c) != states.end());
        }
    }

    TEST_CASE("bit flips, truncation and forged headers give an error or a valid prefix state")
    {
        gen::SphereOptions so;
        so.frequency = 8;
        so.unevenness = 3.0f;
        const IndexedMesh m = gen::make_sphere(so);
        const Hierarchy h = make_hierarchy(m, 2);
        stream::WriteOptions wo;
        wo.records_per_block = 64;
        const std::string good = stream::encode(h, wo);
        const stream::Decoder ref = decode(good, good.size());
        REQUIRE(ref.complete());
        std::mt19937_64 rng(11);
        for (int i = 0; i < 3000; ++i)
        {
            std::string bad = good;
            const std::size_t bit = i < 8 * int(stream::kFileHeaderSize + 48) ? std::size_t(i) : rng() % (8 * bad.size());
            bad[bit / 8] = char(bad[bit / 8] ^ (1 << (bit % 8)));
            stream::Decoder d = decode(bad, bad.size());
            d.finish();
            CHECK((!d.error().empty() || d.complete()));
            CHECK(d.blocks().size() <= ref.blocks().size());
            if (d.has_mesh())
                CHECK(d.mesh().is_valid());
        }
        // future version, with a valid checksum
        std::string future = good;
        future[4] = 2;
        const std::uint64_t sum = XXH64(future.data(), 48, 0);
        std::memcpy(future.data() + 48, &sum, 8);
        CHECK(decode(future, future.size()).error().find("newer") != std::string::npos);
        // a block claiming a huge uncompressed size, checksum made valid
        std::string huge = good;
        const std::uint32_t claim = 0xfffffff0u;
        std::memcpy(huge.data() + stream::kFileHeaderSize + 12, &claim, 4);
        std::uint32_t csize;
        std::memcpy(&csize, huge.data() + stream::kFileHeaderSize + 8, 4);
        const std::string region = huge.substr(stream::kFileHeaderSize, 40) + huge.substr(stream::kFileHeaderSize + 48, csize);
        const std::uint64_t bsum = XXH64(region.data(), region.size(), 0);
        std::memcpy(huge.data() + stream::kFileHeaderSize + 40, &bsum, 8);
        const stream::Decoder dh = decode(huge, huge.size());
        CHECK(!dh.has_mesh());
        CHECK(!dh.error().empty());
        // wrong magic, empty, truncated inside the header
        CHECK(!decode(std::string("GARBAGE") + good.substr(7), good.size()).error().empty());
        CHECK(!decode(good, 30).has_mesh());
        CHECK(decode(good, 30).error().empty()); // just waiting for bytes
    }
}
