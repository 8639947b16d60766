// The progressive stream: exact levels (lossless and quantized), the input at
// the end, deterministic bytes, usable prefixes, no crash on any corruption,
// random access in both directions, and the extract targets.

#include "core/error.h"
#include "core/hierarchy/hierarchy.h"
#include "core/io/mesh_io.h"
#include "core/metrics/hausdorff.h"
#include "core/repair.h"
#include "stream/container.h"
#include "stream/format.h"
#include "stream/replayer.h"
#include "stream/stream.h"
#include "tests/mesh_compare.h"
#include "tests/cli_run.h"
#include "tests/test_data.h"
#include "tools/generators/generators.h"

#include <nlohmann/json.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>

using namespace meshres;
namespace fs = std::filesystem;

namespace {

Hierarchy make_hierarchy(const IndexedMesh& m, unsigned levels)
{
    HierarchyOptions o = relative_hierarchy_options(m, 0.002, levels);
    o.measure_hausdorff = false;
    return build_hierarchy(m, o);
}

// A forged file header made valid again: its checksum (the low 32 bits of
// XXH64 of the bytes before it) recomputed.
void rechecksum_file_header(std::string& s)
{
    const std::uint32_t sum = stream::detail::file_header_checksum(reinterpret_cast<const std::uint8_t*>(s.data()));
    std::memcpy(s.data() + stream::kFileHeaderSize - 4, &sum, 4);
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

// A small, unevenly tessellated sphere: a stream of a few kilobytes.
IndexedMesh uneven_sphere(int frequency)
{
    gen::SphereOptions so;
    so.frequency = frequency;
    so.unevenness = 3.0f;
    return gen::make_sphere(so);
}

IndexedMesh snapped(IndexedMesh m, const stream::Quantization& q)
{
    for (auto& p : m.positions)
        p = q.snap(p);
    return m;
}

stream::WriteOptions quantized(int bits, std::uint32_t records_per_block = 4096, int cell_bits = -1)
{
    stream::WriteOptions o;
    o.quantize_bits = bits;
    o.records_per_block = records_per_block;
    o.cell_bits = cell_bits;
    return o;
}

// A stream's configuration in the tests that run over several: grid bits
// (0: lossless) and cells (-1: the writer's choice, which is none for these
// small meshes; VertexCells).
struct Coding
{
    int bits;
    int cell_bits = -1;
};

using Run = test::CliRun;
using test::slurp;
Run run_cli(const std::string& args, const fs::path& dir) { return test::cli(args, dir); }

// `meshres build` of a bundled sample into `mrs`, which must succeed.
void build_sample(const fs::path& d, const std::string& sample_name, const std::string& mrs, const std::string& options)
{
    REQUIRE(run_cli("build " + (test::samples_dir() / sample_name).string() + " -o " + mrs + " " + options + " -q", d)
                .code == 0);
}

// `meshres info --json` of a stream, which must succeed.
nlohmann::json info_json(const fs::path& d, const std::string& mrs)
{
    const Run info = run_cli("info " + mrs + " --json", d);
    REQUIRE(info.code == 0);
    return nlohmann::json::parse(info.out);
}

// Mean bucket (bit length of the zigzag residual) of the refinement blocks'
// in-plane buckets of new vertices and moves (sections 5 and 7; section 6
// also holds mode bytes) and of all along-normal ones (section 8).
struct BucketMeans
{
    double in_plane = 0, along_normal = 0;
    std::uint64_t positions = 0;
};
BucketMeans position_bucket_means(const std::string& bytes)
{
    using namespace stream;
    using namespace stream::detail;
    std::uint64_t sum_plane = 0, n_plane = 0, sum_normal = 0, n_normal = 0;
    std::string why;
    std::vector<std::string> sec;
    for (const BlockView& b : block_views(bytes))
    {
        const BlockHeader& bh = b.header;
        if (bh.kind == BlockKind::refinement)
        {
            REQUIRE(unpack_sections(b.payload(), bh.stored_size, bh.raw_size, BlockKind::refinement, sec, why));
            for (const unsigned s : {unsigned(kSecNewPos), unsigned(kSecMovePos)})
                for (const unsigned char b : sec[s])
                {
                    sum_plane += b;
                    ++n_plane;
                }
            for (const unsigned char b : sec[kSecAlongNormal])
            {
                sum_normal += b;
                ++n_normal;
            }
        }
    }
    BucketMeans m;
    m.positions = n_normal;
    if (n_plane && n_normal)
    {
        m.in_plane = double(sum_plane) / double(n_plane);
        m.along_normal = double(sum_normal) / double(n_normal);
    }
    return m;
}

IndexedMesh sample(const std::string& name)
{
    IndexedMesh m = read_mesh(test::samples_dir() / name);
    repair(m);
    return m;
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
            for (const std::size_t tile : {std::size_t(0), std::size_t(64)}) // waves, and tile by tile
        {
            CAPTURE(tile);
            const Hierarchy h = make_hierarchy(m, 3);
            stream::WriteOptions wo;
            wo.tile_vertices = tile;
            const std::string bytes = stream::encode(h, wo);
            CHECK(bytes == stream::encode(h, wo)); // deterministic
            if (tile > 0)
                CHECK(bytes != stream::encode(h)); // another order of the same records
            const stream::Decoder full = decode(bytes, bytes.size());
            REQUIRE(full.error().empty());
            CHECK(full.complete());
            CHECK(full.mesh().is_valid());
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
            MESSAGE("lossless stream, tiles of " << tile << ": " << bytes.size() << " bytes, " << full.blocks().size() << " blocks, "
                                        << full.records_applied() << " records, "
                                        << 8.0 * double(bytes.size()) / double(m.n_vertices())
                                        << " bits per input vertex");
        }
    }

    TEST_CASE("quantized: every level is the builder's snapped to the grid, within half a step")
    {
        const IndexedMesh m = sample("fandisk.off");
        const Hierarchy h = make_hierarchy(m, 4);
        struct Config
        {
            int bits;
            std::size_t tile;
            int cell_bits;
            stream::KeptPrediction kept = stream::KeptPrediction::equation4;
            bool opposite = true; // right wings by opposition
        };
        constexpr auto mirror = stream::KeptPrediction::mirror; // build --fast-replay, with opposite false
        constexpr auto eq4 = stream::KeptPrediction::equation4;
        for (const Config c : {Config{8, 0, -1}, Config{14, 0, -1}, Config{30, 0, -1}, Config{14, 256, -1},
                               Config{14, 0, 3}, Config{14, 256, 3}, Config{30, 256, 5}, Config{8, 0, 1},
                               Config{8, 0, -1, mirror, false}, Config{14, 0, -1, mirror, false},
                               Config{30, 256, 5, mirror, false}, Config{14, 0, -1, mirror, true},
                               Config{14, 0, -1, eq4, false}})
        {
            CAPTURE(c.bits);
            CAPTURE(c.tile);
            CAPTURE(c.cell_bits);
            CAPTURE(int(c.kept));
            CAPTURE(c.opposite);
            stream::WriteOptions wo = quantized(c.bits, 4096, c.cell_bits);
            wo.tile_vertices = c.tile;
            wo.kept_prediction = c.kept;
            wo.right_wing_by_opposition = c.opposite;
            const std::string bytes = stream::encode(h, wo);
            CHECK(bytes == stream::encode(h, wo));
            const stream::Decoder full = decode(bytes, bytes.size());
            REQUIRE(full.error().empty());
            REQUIRE(full.complete());
            CHECK(full.info().kept_by_equation4 == (c.kept == stream::KeptPrediction::equation4));
            CHECK(full.info().right_wing_by_opposition == c.opposite);
            const stream::Quantization& q = full.info().quantization;
            REQUIRE(q.bits == c.bits);
            if (c.cell_bits >= 0)
                CHECK(full.info().cell_bits == unsigned(c.cell_bits));
            else // the writer's choice for this small mesh: none
                CHECK(full.info().cell_bits == 0);
            CHECK(full.mesh().is_valid());
            // The finest state is the input on the grid.
            CHECK(test::canonical(full.mesh().to_indexed()) == test::canonical(snapped(m, q)));
            for (std::size_t k = 0; k < h.levels.size(); ++k)
            {
                CAPTURE(k);
                const IndexedMesh built = extract_level(h, k);
                const stream::Decoder d = decode(bytes, bytes.size(), std::uint16_t(k));
                REQUIRE(d.error().empty());
                const IndexedMesh got = d.mesh().to_indexed();
                CHECK(test::canonical(got) == test::canonical(snapped(built, q)));
                CHECK(got.n_faces() == built.n_faces());
                // Snapping moves a coordinate by at most half a step (plus
                // the float rounding of the grid position).
                double worst = 0;
                for (const auto& p : built.positions)
                    for (int i = 0; i < 3; ++i)
                        worst = std::max(worst, std::abs(double(q.snap(p)[i]) - double(p[i])) -
                                                    std::abs(double(p[i])) * 6e-8);
                CHECK(worst <= 0.5 * q.step * (1 + 1e-9));
            }
            if (c.bits == 14 && c.tile == 0 && c.cell_bits < 0)
                MESSAGE("fandisk, 14 bits, kept prediction " << int(c.kept) << ", right wings by opposition "
                                                             << c.opposite << ": " << bytes.size() << " bytes, "
                                             << 8.0 * double(bytes.size()) / double(m.n_vertices())
                                             << " bits per input vertex; lossless: " << stream::encode(h).size()
                                             << " bytes");
        }
        CHECK_THROWS_AS(stream::encode(h, quantized(7)), InvalidArgument);
        CHECK_THROWS_AS(stream::encode(h, quantized(31)), InvalidArgument);
        CHECK_THROWS_AS(stream::encode(h, quantized(14, 4096, 6)), InvalidArgument);
        CHECK_THROWS_AS(stream::encode(h, quantized(14, 4096, -2)), InvalidArgument);
        // Lossless streams name vertices by number whatever cell_bits says,
        // and predict kept vertices by the mirror image whatever
        // kept_prediction says (the flag is for quantized streams only).
        const std::string lossless = stream::encode(h);
        CHECK(stream::encode(h, quantized(0, 4096, 3)) == lossless);
        stream::WriteOptions lossless_mirror;
        lossless_mirror.kept_prediction = stream::KeptPrediction::mirror;
        CHECK(stream::encode(h, lossless_mirror) == lossless);
        CHECK_FALSE(decode(lossless, lossless.size()).info().kept_by_equation4);
        // Right wings by their ring offset in a lossless stream: another
        // stream, the same finest state, bit for bit.
        stream::WriteOptions lossless_offset;
        lossless_offset.right_wing_by_opposition = false;
        const std::string offset = stream::encode(h, lossless_offset);
        CHECK(offset != lossless);
        CHECK(decode(lossless, lossless.size()).info().right_wing_by_opposition);
        CHECK_FALSE(decode(offset, offset.size()).info().right_wing_by_opposition);
        CHECK(test::canonical(decode(offset, offset.size()).mesh().to_indexed()) ==
              test::canonical(decode(lossless, lossless.size()).mesh().to_indexed()));
    }

    TEST_CASE("prefixes decode to states the full stream passes through, further as they grow")
    {
        const IndexedMesh m = sphere_mesh();
        const Hierarchy h = make_hierarchy(m, 3);
        for (const Coding c : {Coding{0}, Coding{14}, Coding{14, 3}})
        {
            CAPTURE(c.bits);
            CAPTURE(c.cell_bits);
            const std::string bytes = stream::encode(h, quantized(c.bits, 256, c.cell_bits));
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
                // The replayer indexes the same prefix and reaches the same state.
                stream::Replayer r(bytes.substr(0, n));
                CHECK(r.blocks().size() == d.blocks().size());
                REQUIRE(r.step_to(r.records_available()));
                CHECK(test::canonical(r.extract()) == c);
            }
        }
    }

    TEST_CASE("bit flips, truncation and forged headers give an error or a valid prefix state")
    {
        const Hierarchy h = make_hierarchy(uneven_sphere(8), 2);
        for (const Coding c : {Coding{0}, Coding{12}, Coding{12, 2}})
        {
            const int bits = c.bits;
            CAPTURE(bits);
            CAPTURE(c.cell_bits);
            const std::string good = stream::encode(h, quantized(bits, 64, c.cell_bits));
            const stream::Decoder ref = decode(good, good.size());
            REQUIRE(ref.complete());
            std::mt19937_64 rng(11);
            for (int i = 0; i < 3000; ++i)
            {
                std::string bad = good;
                const std::size_t bit =
                    i < 8 * int(stream::kFileHeaderSize + stream::kMaxBlockHeaderSize) ? std::size_t(i)
                                                                                        : rng() % (8 * bad.size());
                bad[bit / 8] = char(bad[bit / 8] ^ (1 << (bit % 8)));
                stream::Decoder d = decode(bad, bad.size());
                d.finish();
                CHECK(!d.error().empty()); // the checksums cover every byte
                CHECK(d.blocks().size() <= ref.blocks().size());
                if (d.has_mesh())
                    CHECK(d.mesh().is_valid());
                if (i % 10 == 0) // the replayer too: an error or a valid state
                {
                    try
                    {
                        stream::Replayer r(bad);
                        r.step_to(r.records_available());
                        CHECK(r.mesh().is_valid());
                    }
                    catch (const InputError&)
                    {
                    }
                }
            }
            // future and past versions, with a valid checksum
            for (const std::uint16_t version : {std::uint16_t(stream::kVersion + 1), std::uint16_t(stream::kVersion - 1)})
            {
                std::string other = good;
                std::memcpy(other.data() + 4, &version, 2);
                rechecksum_file_header(other);
                const std::string e = decode(other, other.size()).error();
                CHECK(e.find("version " + std::to_string(version)) != std::string::npos);
                CHECK_THROWS_AS(stream::Replayer{other}, InputError);
            }
            // cell bits out of range (or on a lossless stream), or only different, with a valid checksum
            for (const std::uint8_t cell_bits : {std::uint8_t(6), std::uint8_t(255), std::uint8_t(bits == 0 ? 1 : 5)})
            {
                std::string other = good;
                other[45] = char(cell_bits);
                rechecksum_file_header(other);
                stream::Decoder d = decode(other, other.size());
                if (cell_bits > 5 || bits == 0)
                {
                    CHECK(d.error().find("cell size") != std::string::npos);
                    CHECK_THROWS_AS(stream::Replayer{other}, InputError);
                }
                else if (d.has_mesh()) // other ranks: records that do not fit, or another valid mesh
                    CHECK(d.mesh().is_valid());
            }
            // Other file-header refusals (FORMAT.md "Reader rules"), each
            // with a valid checksum: the reader names the problem.
            auto refused = [&](const char* what, auto&& forge, const std::string& expected) {
                CAPTURE(what);
                std::string other = good;
                forge(other);
                rechecksum_file_header(other);
                CHECK(decode(other, other.size()).error().find(expected) != std::string::npos);
                CHECK_THROWS_AS(stream::Replayer{other}, InputError);
            };
            auto put_f32 = [](std::string& t, std::size_t at, float v) { std::memcpy(t.data() + at, &v, 4); };
            auto put_u32 = [](std::string& t, std::size_t at, std::uint32_t v) { std::memcpy(t.data() + at, &v, 4); };
            refused("NaN box", [&](std::string& t) { put_f32(t, 20, std::numeric_limits<float>::quiet_NaN()); },
                    "bad bounding box");
            refused("infinite box", [&](std::string& t) { put_f32(t, 36, std::numeric_limits<float>::infinity()); },
                    "bad bounding box");
            refused("min above max", [&](std::string& t) { put_f32(t, 20, 1e30f); }, "bad bounding box");
            refused("no levels", [&](std::string& t) { put_u32(t, 8, 0); }, "no blocks or no levels");
            refused("no blocks", [&](std::string& t) { put_u32(t, 12, 0); }, "no blocks or no levels");
            refused("unknown flag", [&](std::string& t) { t[6] = char(t[6] | 0x10); }, "unsupported stream flags");
            for (const std::uint8_t b : {std::uint8_t(bits == 0 ? 12 : 7), std::uint8_t(31)})
                refused("quantization bits", [&](std::string& t) { t[44] = char(b); }, "bad quantization");
            // A header flag toggled, with a valid checksum.
            auto toggled = [&](std::uint16_t flag) {
                std::string other = good;
                other[6] = char(other[6] ^ flag);
                rechecksum_file_header(other);
                return other;
            };
            // the right-wing flag: records read the other way (an error, or
            // another valid mesh)
            {
                const std::string other = toggled(stream::kFlagRightWingOpposite);
                stream::Decoder d = decode(other, other.size());
                d.finish();
                if (d.has_mesh())
                    CHECK(d.mesh().is_valid());
            }
            // the kept-prediction flag: refused on a lossless stream; on a
            // quantized one, records predicted the other way (an error, or
            // another valid mesh)
            {
                const std::string other = toggled(stream::kFlagKeptByEquation4);
                stream::Decoder d = decode(other, other.size());
                d.finish();
                if (bits == 0)
                {
                    CHECK(d.error().find("unsupported stream flags") != std::string::npos);
                    CHECK_THROWS_AS(stream::Replayer{other}, InputError);
                }
                else if (d.has_mesh())
                    CHECK(d.mesh().is_valid());
            }
            // a block claiming a huge uncompressed size, checksum made valid
            const stream::detail::BlockView base = stream::detail::block_views(good).front();
            stream::detail::BlockHeader claim = base.header;
            claim.raw_size = 0xfffffff0u;
            const std::string huge =
                good.substr(0, stream::kFileHeaderSize) +
                stream::detail::serialize_block(
                    claim, std::string(reinterpret_cast<const char*>(base.payload()), base.header.stored_size)) +
                good.substr(stream::kFileHeaderSize + base.header.header_size + base.header.stored_size);
            const stream::Decoder dh = decode(huge, huge.size());
            CHECK(!dh.has_mesh());
            CHECK(!dh.error().empty());
            // wrong magic, empty, truncated inside the header
            CHECK(!decode(std::string("GARBAGE") + good.substr(7), good.size()).error().empty());
            CHECK(!decode(good, 30).has_mesh());
            CHECK(decode(good, 30).error().empty()); // just waiting for bytes
        }
    }

    TEST_CASE("bytes after the last block are an error, and the state after the last block stands")
    {
        const Hierarchy h = make_hierarchy(uneven_sphere(6), 2);
        const std::string good = stream::encode(h, quantized(12, 64));
        const stream::Decoder ref = decode(good, good.size());
        REQUIRE(ref.complete());
        REQUIRE(ref.error().empty());
        const auto expected = test::canonical(ref.mesh().to_indexed());
        for (const std::string& extra : {std::string(1, '\0'), std::string("MRS1 another stream"), good})
        {
            CAPTURE(extra.size());
            const std::string bad = good + extra;
            // fed at once, and in two feeds with the extra bytes after the stream's end
            for (const std::size_t split : {bad.size(), good.size()})
            {
                stream::Decoder d;
                d.feed(bad.data(), split);
                d.feed(bad.data() + split, bad.size() - split);
                d.finish();
                CHECK(d.complete());
                CHECK(d.error().find("after the last block, which ends at byte " + std::to_string(good.size())) !=
                      std::string::npos);
                CHECK(test::canonical(d.mesh().to_indexed()) == expected);
            }
            stream::Replayer r(bad);
            CHECK(!r.complete());
            CHECK(r.error() == std::to_string(extra.size()) + " bytes after the last block, which ends at byte " +
                                   std::to_string(good.size()) + " (a damaged or concatenated file)");
            REQUIRE(r.records_available() == ref.records_applied());
            REQUIRE(r.step_to(r.records_available()));
            CHECK(test::canonical(r.mesh().to_indexed()) == expected);
            // read_file stops reading at the last block: it must still look further
            const fs::path path = fs::temp_directory_path() / "meshres_trailing.mrs";
            test::spit(path, bad);
            const stream::Decoder f = stream::read_file(path);
            CHECK(f.error().find("after the last block") != std::string::npos);
            fs::remove(path);
        }
        // nothing after it: no error, through read_file too
        const fs::path path = fs::temp_directory_path() / "meshres_trailing.mrs";
        test::spit(path, good);
        CHECK(stream::read_file(path).error().empty());
        CHECK(stream::Replayer::open(path).complete());
        fs::remove(path);
    }

    TEST_CASE("a block header whose counts do not match its records is an error, even with a valid checksum")
    {
        // The counts are the index a reader seeks by (--vertices, --faces,
        // info): a crafted stream must not get a wrong one past the readers.
        const Hierarchy h = make_hierarchy(uneven_sphere(6), 2);
        for (const int bits : {0, 12})
        {
            CAPTURE(bits);
            const std::string good = stream::encode(h, quantized(bits, 64));
            const std::vector<stream::detail::BlockView> views = stream::detail::block_views(good);
            REQUIRE(views.size() >= 3);
            for (const std::size_t k : {std::size_t(0), std::size_t(1), views.size() - 1})
                for (const bool faces : {false, true})
                {
                    CAPTURE(k);
                    CAPTURE(faces);
                    const stream::detail::BlockView& v = views[k];
                    stream::detail::BlockHeader forged = v.header;
                    (faces ? forged.faces : forged.vertices) += 1;
                    if (v.header.kind == stream::BlockKind::base) // its counts are what it decodes
                    {
                        forged.items = forged.vertices;
                        forged.items2 = forged.faces;
                    }
                    const std::size_t end = v.offset + v.header.header_size + v.header.stored_size;
                    const std::string bad =
                        good.substr(0, v.offset) +
                        stream::detail::serialize_block(
                            forged, std::string(reinterpret_cast<const char*>(v.payload()), v.header.stored_size)) +
                        good.substr(end);
                    stream::Decoder d = decode(bad, bad.size());
                    d.finish();
                    CHECK(d.blocks().size() == k); // the forged block is not accepted
                    if (k == 0)
                    {
                        CHECK(d.error().find("block 0: ") != std::string::npos);
                        CHECK_THROWS_AS(stream::Replayer{bad}, InputError);
                        continue;
                    }
                    CHECK(d.error().find("block " + std::to_string(k) + ": its header says") != std::string::npos);
                    REQUIRE(d.has_mesh());
                    CHECK(d.mesh().is_valid());
                    stream::Replayer r(bad);
                    r.step_to(r.records_available());
                    CHECK(r.error().find("block " + std::to_string(k) + ": its header says") != std::string::npos);
                    CHECK(r.mesh().is_valid());
                }
            // A refinement block claiming no record is never opened to
            // replay: the index checks it (its state is the one before it,
            // its sections hold nothing).
            const stream::detail::BlockView& last = views.back();
            stream::detail::BlockHeader none = last.header;
            none.items = 0;
            const std::string bad =
                good.substr(0, last.offset) +
                stream::detail::serialize_block(
                    none, std::string(reinterpret_cast<const char*>(last.payload()), last.header.stored_size)) +
                good.substr(last.offset + last.header.header_size + last.header.stored_size);
            stream::Decoder d = decode(bad, bad.size());
            d.finish();
            CHECK(d.blocks().size() == views.size() - 1);
            CHECK(!d.error().empty());
            stream::Replayer r(bad);
            CHECK(r.blocks().size() == views.size() - 1);
            CHECK(r.error().find("block " + std::to_string(views.size() - 1) + ": it holds no record") !=
                  std::string::npos);
            std::uint64_t before = 0; // the records of the blocks before it
            for (std::size_t i = 1; i + 1 < views.size(); ++i)
                before += views[i].header.items;
            CHECK(r.records_available() == before);
        }
    }

    TEST_CASE("a block inside the stream that says it ends the input level does not stop a decoder reading all")
    {
        // kInputLevel as the stop level means "decode all": the Decoder must
        // not stop at a forged block of that level and report a stream it
        // did not finish as whole, nor disagree with the Replayer.
        const Hierarchy h = make_hierarchy(uneven_sphere(6), 2);
        const std::string good = stream::encode(h, quantized(12, 64));
        const std::vector<stream::detail::BlockView> views = stream::detail::block_views(good);
        REQUIRE(views.size() >= 4);
        const stream::detail::BlockView& v = views[views.size() / 2];
        stream::detail::BlockHeader forged = v.header;
        forged.level = stream::kInputLevel;
        forged.flags = std::uint8_t(forged.flags | stream::kBlockEndsLevel);
        const std::string bad =
            good.substr(0, v.offset) +
            stream::detail::serialize_block(forged,
                                            std::string(reinterpret_cast<const char*>(v.payload()), v.header.stored_size)) +
            good.substr(v.offset + v.header.header_size + v.header.stored_size);
        stream::Decoder d = decode(bad, bad.size());
        d.finish();
        CHECK(d.complete());
        CHECK(d.error().empty());
        CHECK(d.blocks().size() == views.size());
        stream::Replayer r(bad);
        CHECK(r.complete());
        REQUIRE(r.step_to(r.records_available()));
        CHECK(test::canonical(r.mesh().to_indexed()) == test::canonical(d.mesh().to_indexed()));
    }

    TEST_CASE("flipping any single bit, each in turn: an error and a state the full stream passes through")
    {
        // Every bit of a small stream, not a sample: the checksums cover every
        // byte, so each flip must be caught, and decoding must stop at the
        // state after the last intact block, exactly.
        const IndexedMesh m = uneven_sphere(4);
        const Hierarchy h = make_hierarchy(m, 2);
        for (const Coding c : {Coding{0}, Coding{12}, Coding{12, 2}})
        {
            const int bits = c.bits;
            CAPTURE(bits);
            CAPTURE(c.cell_bits);
            const std::string good = stream::encode(h, quantized(bits, 48, c.cell_bits));
            const stream::Decoder ref = decode(good, good.size());
            REQUIRE(ref.complete());
            REQUIRE(ref.blocks().size() >= 4);
            // The state after each number of whole blocks.
            std::vector<decltype(test::canonical(m))> states(ref.blocks().size() + 1);
            for (std::size_t b = 0; b < ref.blocks().size(); ++b)
            {
                const stream::Decoder p =
                    decode(good, std::size_t(ref.blocks()[b].offset + ref.blocks()[b].size));
                REQUIRE(p.blocks().size() == b + 1);
                states[b + 1] = test::canonical(p.mesh().to_indexed());
            }
            std::size_t caught = 0;
            for (std::size_t bit = 0; bit < 8 * good.size(); ++bit)
            {
                std::string bad = good;
                bad[bit / 8] = char(bad[bit / 8] ^ (1 << (bit % 8)));
                stream::Decoder d = decode(bad, bad.size());
                d.finish();
                if (d.error().empty() || d.blocks().size() >= ref.blocks().size())
                {
                    FAIL_CHECK("bit " << bit << " of " << 8 * good.size() << " went unnoticed");
                    continue;
                }
                ++caught;
                if (d.has_mesh())
                {
                    REQUIRE(!d.stopped_inside_block());
                    CHECK(test::canonical(d.mesh().to_indexed()) == states[d.blocks().size()]);
                }
                if (bit % 4 == 0) // the replayer reaches the same state, or refuses a stream with no base
                {
                    try
                    {
                        stream::Replayer r(bad);
                        CHECK(!r.complete());
                        r.step_to(r.records_available());
                        CHECK(test::canonical(r.extract()) == states[r.blocks().size()]);
                    }
                    catch (const InputError&)
                    {
                        CHECK(!d.has_mesh());
                    }
                }
            }
            CHECK(caught == 8 * good.size());
            MESSAGE(bits << "-bit positions: " << 8 * good.size() << " flips, " << ref.blocks().size() << " blocks");
        }
    }

    TEST_CASE("forged records with valid checksums: an error or a valid mesh, never a crash")
    {
        // Bit flips inside the decompressed sections, repacked with correct
        // sizes and checksums: only the record checks stand between them and
        // the mesh.
        const IndexedMesh m = uneven_sphere(8);
        HierarchyOptions o = relative_hierarchy_options(m, 0.002, 2);
        o.measure_hausdorff = false;
        const Hierarchy plane = build_hierarchy(m, o);
        o.normalize.collapse.placement = CollapsePlacement::endpoint; // splits with kept-vertex modes
        const Hierarchy endpoint = build_hierarchy(m, o);
        for (const int bits : {0, 12, -12, 13}) // -12: endpoint; 13: 12 bits and cells
        {
            CAPTURE(bits);
            const Hierarchy& h = bits < 0 ? endpoint : plane;
            const std::string good = stream::encode(h, quantized(bits == 13 ? 12 : std::abs(bits), 64, bits == 13 ? 2 : -1));
            // Block offsets.
            const std::vector<stream::detail::BlockView> blocks = stream::detail::block_views(good);
            std::mt19937_64 rng(std::uint64_t(5 + bits));
            CHECK(decode(good, good.size()).info().split_modes == (bits < 0));
            int errors = 0;
            for (int i = 0; i < 600; ++i)
            {
                const stream::detail::BlockView& block = blocks[rng() % blocks.size()];
                stream::detail::BlockHeader bh = block.header;
                std::string why;
                std::vector<std::string> sec;
                REQUIRE(stream::detail::unpack_sections(block.payload(), bh.stored_size, bh.raw_size, bh.kind, sec, why));
                std::size_t s = rng() % sec.size();
                while (sec[s].empty())
                    s = (s + 1) % sec.size();
                const std::size_t bit = rng() % (8 * sec[s].size());
                sec[s][bit / 8] = char(sec[s][bit / 8] ^ (1 << (bit % 8)));
                const std::string payload = stream::detail::pack_sections(bh.kind, sec, 3, bh.raw_size);
                const std::string bad = good.substr(0, block.offset) + stream::detail::serialize_block(bh, payload) +
                                        good.substr(block.offset + block.header.header_size + block.header.stored_size);
                stream::Decoder d = decode(bad, bad.size());
                errors += !d.error().empty();
                if (d.has_mesh())
                    CHECK(d.mesh().is_valid());
                try
                {
                    stream::Replayer r(bad);
                    r.step_to(r.records_available());
                    CHECK(r.mesh().is_valid());
                    r.step_to(r.records_available() / 2);
                    CHECK(r.mesh().is_valid());
                }
                catch (const InputError&)
                {
                }
            }
            MESSAGE(errors << " of 600 forged streams were refused");
            CHECK(errors > 0);
        }
    }

    TEST_CASE("the replayer moves both ways: back to a state is bit-identical to reaching it directly")
    {
        const IndexedMesh m = sample("elephant-with-holes.off"); // boundaries: one-sided splits and collapses
        const Hierarchy h = make_hierarchy(m, 4);
        for (const Coding c : {Coding{0}, Coding{14}, Coding{14, 3}})
        {
            CAPTURE(c.bits);
            CAPTURE(c.cell_bits);
            const std::string bytes = stream::encode(h, quantized(c.bits, 500, c.cell_bits));
            stream::Replayer walker(bytes);
            const std::uint64_t n = walker.records_available();
            REQUIRE(n == walker.info().records);
            std::mt19937_64 rng(3);
            for (int i = 0; i < 12; ++i)
            {
                std::uint64_t a = rng() % (n + 1), b = rng() % (n + 1);
                if (a > b)
                    std::swap(a, b);
                stream::ReplayerOptions no_undo;
                no_undo.undo = false;
                stream::Replayer direct(bytes, "direct", no_undo);
                REQUIRE(direct.step_to(a));
                const auto state_a = test::canonical(direct.extract());
                REQUIRE(direct.step_to(b));
                const auto state_b = test::canonical(direct.extract());
                CAPTURE(a);
                CAPTURE(b);
                REQUIRE(walker.step_to(a));
                REQUIRE(walker.step_to(b));
                CHECK(test::canonical(walker.extract()) == state_b);
                REQUIRE(walker.step_to(a)); // backwards, by undoing
                CHECK(walker.position() == a);
                CHECK(walker.mesh().is_valid());
                CHECK(test::canonical(walker.extract()) == state_a);
                REQUIRE(walker.step_to(b)); // and forwards again
                CHECK(test::canonical(walker.extract()) == state_b);
            }
            // Past the end: false at the last state, and the stream is still whole.
            CHECK_FALSE(walker.step_to(n + 5));
            CHECK(walker.position() == n);
            CHECK(walker.complete());
            CHECK(walker.error().empty());
            // Every level, visited in a scrambled order, is the level.
            std::vector<std::size_t> order{2, 0, 3, 1, 0, 2};
            std::size_t visited = 0;
            for (const std::size_t k : order)
            {
                if (k >= h.levels.size())
                    continue;
                ++visited;
                walker.seek_level(std::uint16_t(k));
                const stream::Quantization q = walker.info().quantization;
                CHECK(test::canonical(walker.extract()) == test::canonical(snapped(extract_level(h, k), q)));
            }
            CHECK(visited >= 4); // levels 0, 1 and 2 at least
        }
    }

    TEST_CASE("vertex, face and error targets")
    {
        const IndexedMesh m = sample("three_peaks.off");
        const Hierarchy h = make_hierarchy(m, 4);
        const std::string bytes = stream::encode(h, quantized(14, 300));
        stream::Replayer r(bytes);
        // Counts of every state, by a plain forward walk.
        std::vector<std::size_t> vertices, faces;
        {
            stream::ReplayerOptions no_undo;
            no_undo.undo = false;
            stream::Replayer w(bytes, "w", no_undo);
            for (std::uint64_t i = 0;; ++i)
            {
                vertices.push_back(w.mesh().n_vertices());
                faces.push_back(w.mesh().n_faces());
                if (i == w.records_available())
                    break;
                REQUIRE(w.step_to(i + 1));
            }
        }
        auto first_at_least = [](const std::vector<std::size_t>& c, std::size_t n) {
            for (std::size_t i = 0; i < c.size(); ++i)
                if (c[i] >= n)
                    return i;
            return std::size_t(std::max_element(c.begin(), c.end()) - c.begin());
        };
        const std::size_t vmax = *std::max_element(vertices.begin(), vertices.end());
        const std::size_t fmax = *std::max_element(faces.begin(), faces.end());
        for (const std::size_t n : {std::size_t(0), vertices[0], vertices[0] + 1, vmax / 2, vmax - 1, vmax, vmax + 10})
        {
            CAPTURE(n);
            CHECK(r.seek_vertices(n) == first_at_least(vertices, n));
            CHECK(r.mesh().n_vertices() == vertices[r.position()]);
        }
        for (const std::size_t n : {std::size_t(1), faces[0] + 3, fmax / 3, fmax, fmax * 2})
        {
            CAPTURE(n);
            CHECK(r.seek_faces(n) == first_at_least(faces, n));
        }
        // Error: the first block whose bound is small enough.
        const auto& blocks = r.blocks();
        for (const stream::BlockInfo& b : blocks)
        {
            const double e = b.error;
            const std::uint64_t got = r.seek_max_error(e);
            std::size_t first = 0;
            while (double(blocks[first].error) > e)
                ++first;
            CHECK(got == blocks[first].first_record + blocks[first].records);
        }
        CHECK_THROWS_AS(r.seek_max_error(-1), InvalidArgument);
        CHECK(r.seek_max_error(1e30) == 0);
    }

    TEST_CASE("extract --resolution L lands within 2% of L for 20 lengths between the finest and coarsest")
    {
        const fs::path d = test::scratch_dir("stream_resolution");
        const std::string mrs = (d / "f.mrs").string();
        build_sample(d, "fandisk.off", mrs, "--levels 5 --quantize 14");
        const auto j = info_json(d, mrs);
        REQUIRE(j["states"].size() >= 4);
        const double coarse = j["states"].front()["resolution"].get<double>();
        const double fine = j["states"].back()["resolution"].get<double>();
        REQUIRE(fine < coarse);
        double worst = 0;
        for (int i = 0; i < 20; ++i)
        {
            const double l = fine * std::pow(coarse / fine, (i + 0.5) / 20.0);
            fs::path out = d / "r";
            out += std::to_string(i) + ".ply";
            std::string args = "extract " + mrs + " -o " + out.string();
            args += " --resolution " + std::to_string(l) + " -q";
            REQUIRE(run_cli(args, d).code == 0);
            const double got = edge_length_stats(read_mesh(out)).median;
            CAPTURE(l);
            CAPTURE(got);
            // The issue asks for 10%; the search over records measures the
            // real mesh, and the README gives 0.45% on fandisk. The nearest
            // block state alone would be far off: levels double.
            CHECK(std::abs(got - l) <= 0.02 * l);
            worst = std::max(worst, std::abs(got - l) / l);
        }
        MESSAGE("worst relative median error over 20 resolutions: " << worst);
        // Targets are exclusive, and checked.
        const Run both = run_cli("extract " + mrs + " -o " + (d / "x.ply").string() + " --level 1 --faces 100", d);
        CHECK(both.code != 0);
        CHECK(both.err.find("mutually exclusive") != std::string::npos);
        CHECK(run_cli("extract " + mrs + " -o " + (d / "x.ply").string() + " --resolution -1", d).code != 0);
        const Run q7 = run_cli("build " + (test::samples_dir() / "fandisk.off").string() + " -o " +
                                   (d / "q.mrs").string() + " --quantize 7",
                               d);
        CHECK(q7.code != 0);
        CHECK(q7.err.find("between 8 and 30") != std::string::npos);
        CHECK(!fs::exists(d / "q.mrs"));
    }

    TEST_CASE("info agrees with extract at every level")
    {
        const fs::path d = test::scratch_dir("stream_info");
        const std::string mrs = (d / "e.mrs").string();
        build_sample(d, "elephant-with-holes.off", mrs, "--levels 4 --quantize 16");
        const auto j = info_json(d, mrs);
        CHECK(j["quantization"]["bits"] == 16);
        CHECK(j["complete"] == true);
        REQUIRE(j["states"].size() == 5); // levels 0-3 and the input
        for (const auto& s : j["states"])
        {
            const std::string level = s["level"].is_string() ? "" : " --level " + s["level"].dump();
            const fs::path out = d / "l.ply";
            REQUIRE(run_cli("extract " + mrs + " -o " + out.string() + level + " -q", d).code == 0);
            const IndexedMesh x = read_mesh(out);
            CAPTURE(level);
            CHECK(x.n_vertices() == s["vertices"].get<std::size_t>());
            CHECK(x.n_faces() == s["faces"].get<std::size_t>());
            CHECK(float(edge_length_stats(x).median) == s["resolution"].get<float>());
            CHECK(edge_length_stats(x).spread == doctest::Approx(s["spread"].get<double>()).epsilon(1e-9));
            CHECK(s["bits_per_vertex"].get<double>() ==
                  doctest::Approx(8.0 * s["bytes"][1].get<double>() / double(x.n_vertices())));
        }
        CHECK(j["bits_per_vertex"].get<double>() ==
              doctest::Approx(8.0 * j["bytes"].get<double>() / j["states"].back()["vertices"].get<double>()));
        const Run text = run_cli("info " + mrs, d);
        CHECK(text.out.find("quantized to 16 bits") != std::string::npos);
    }

    TEST_CASE("half-edge collapses (endpoint, hybrid): kept vertices are predicted in place, levels stay exact, the "
              "stream shrinks")
    {
        const IndexedMesh m = sample("fandisk.off");
        HierarchyOptions o = relative_hierarchy_options(m, 0.001, 4);
        o.measure_hausdorff = false;
        const Hierarchy plane = build_hierarchy(m, o);
        stream::WriteOptions levels_only = quantized(14);
        levels_only.down_to_input = false;
        const std::string a = stream::encode(plane, levels_only);
        CHECK_FALSE(decode(a, a.size()).info().split_modes);
        CHECK(decode(a, a.size()).info().right_wing_by_opposition);
        // Kept vertices as mirror images (build --fast-replay), as streams
        // coded them before equation 4 was inverted: half-edge collapses
        // were then the way to a small stream; inverting equation 4 takes
        // most of their advantage.
        stream::WriteOptions mirror_levels = levels_only;
        mirror_levels.kept_prediction = stream::KeptPrediction::mirror;
        const std::string a_mirror = stream::encode(plane, mirror_levels);
        CHECK_FALSE(decode(a_mirror, a_mirror.size()).info().kept_by_equation4);
        CHECK(decode(a, a.size()).info().kept_by_equation4);
        const double bits_plane = 8.0 * double(a_mirror.size()) / double(plane.levels[0].vertices);
        const double bits_inverted = 8.0 * double(a.size()) / double(plane.levels[0].vertices);
        MESSAGE("fandisk levels at 14 bits, equation 4: " << bits_plane << " bits per level-0 vertex with mirrored "
                                                          << "kept vertices, " << bits_inverted << " inverted");
        CHECK(bits_inverted < 0.95 * bits_plane);
        // Hybrid keeps equation 4 where a half-edge collapse would make thin
        // faces: its streams mix all three split modes.
        // Not a structured binding: CAPTURE is a lambda, and clang 14 cannot
        // capture those.
        for (const auto& case_ :
             {std::pair{CollapsePlacement::endpoint, 0.9}, std::pair{CollapsePlacement::hybrid, 0.93}})
        {
            const CollapsePlacement placement = case_.first;
            const double at_most = case_.second;
            CAPTURE(int(placement));
            o.normalize.collapse.placement = placement;
            const Hierarchy h = build_hierarchy(m, o);
            for (const int bits : {0, 14})
            {
                CAPTURE(bits);
                const std::string bytes = stream::encode(h, quantized(bits));
                const stream::Decoder full = decode(bytes, bytes.size());
                REQUIRE(full.error().empty());
                CHECK(full.info().split_modes);
                CHECK_FALSE(full.info().right_wing_by_opposition); // the writer keeps ring offsets with split modes
                const stream::Quantization& q = full.info().quantization;
                CHECK(test::canonical(full.mesh().to_indexed()) == test::canonical(bits ? snapped(m, q) : m));
                for (std::size_t k = 0; k < h.levels.size(); ++k)
                {
                    CAPTURE(k);
                    const stream::Decoder d = decode(bytes, bytes.size(), std::uint16_t(k));
                    REQUIRE(d.error().empty());
                    const IndexedMesh built = extract_level(h, k);
                    CHECK(test::canonical(d.mesh().to_indexed()) == test::canonical(bits ? snapped(built, q) : built));
                }
            }
            // The levels alone at 14 bits, per vertex of level 0: the kept
            // vertex costs next to nothing, the new one a little less than before.
            const std::string b = stream::encode(h, levels_only);
            const double bits_half = 8.0 * double(b.size()) / double(h.levels[0].vertices);
            MESSAGE("fandisk levels at 14 bits: " << bits_plane << " bits per level-0 vertex with equation 4 "
                                                  << "(mirrored kept vertices), " << bits_half << " with placement "
                                                  << int(placement));
            CHECK(bits_half < at_most * bits_plane);
            CHECK(bits_half < 1.05 * bits_inverted); // and they stay at most a little larger than equation 4's
        }
    }

    TEST_CASE("quantized positions code their coordinate along the fan normal in fewer bits than the other two")
    {
        // The offsets of new vertices and of relaxation moves lie along the
        // surface: against the fan's tangent plane the third coordinate is
        // nearly known. On a smooth sphere (coarse enough that curvature keeps
        // the third residual of equation-4 splits near 3/4 of the others) and
        // on a CAD part with creases (1/5 to 1/3 of them).
        struct Case
        {
            const char* name;
            IndexedMesh mesh;
            double at_most;
        };
        const Case cases[] = {{"uneven sphere", uneven_sphere(24), 0.8}, {"fandisk", sample("fandisk.off"), 0.4}};
        for (const Case& c : cases)
            for (const CollapsePlacement placement : {CollapsePlacement::plane_projection, CollapsePlacement::endpoint})
            {
                CAPTURE(c.name);
                CAPTURE(int(placement));
                HierarchyOptions o = relative_hierarchy_options(c.mesh, 0.001, 3);
                o.measure_hausdorff = false;
                o.normalize.collapse.placement = placement;
                const Hierarchy h = build_hierarchy(c.mesh, o);
                const std::string bytes = stream::encode(h, quantized(14));
                const BucketMeans m = position_bucket_means(bytes);
                MESSAGE(std::string(c.name) << std::string(placement == CollapsePlacement::endpoint ? " (endpoint)" : " (plane)")
                               << ": mean bucket " << m.in_plane << " in the tangent plane, " << m.along_normal
                               << " along the normal, over " << m.positions << " positions");
                REQUIRE(m.positions > 1000);
                CHECK(m.along_normal < c.at_most * m.in_plane);
                // Lossless streams keep all three coordinates in their own sections.
                CHECK(position_bucket_means(stream::encode(h, quantized(0))).positions == 0);
            }
    }

    TEST_CASE("build --stop-at-level-0 ends the stream at level 0, exactly")
    {
        const fs::path d = test::scratch_dir("stream_level0");
        const std::string full = (d / "full.mrs").string(), cut = (d / "cut.mrs").string();
        build_sample(d, "three_peaks.off", full, "--levels 3");
        build_sample(d, "three_peaks.off", cut, "--levels 3 --stop-at-level-0");
        const auto jf = info_json(d, full);
        const auto jc = info_json(d, cut);
        CHECK(jc["complete"] == true);
        CHECK(jc["states"].size() + 1 == jf["states"].size()); // no "input" state
        CHECK(jc["states"].back()["level"] == 0);
        CHECK(jc["bytes"].get<std::uint64_t>() < jf["bytes"].get<std::uint64_t>());
        // Its finest state is the full stream's level 0, bit for bit.
        const fs::path a = d / "a.ply", b = d / "b.ply";
        REQUIRE(run_cli("extract " + cut + " -o " + a.string() + " -q", d).code == 0);
        REQUIRE(run_cli("extract " + full + " -o " + b.string() + " --level 0 -q", d).code == 0);
        CHECK(slurp(a) == slurp(b));
    }
}

TEST_SUITE("stream")
{
    TEST_CASE("cells: ranks keep levels exact, and make tile-by-tile order cheap")
    {
        // VertexCells: vertex numbers follow the waves, so one tile's vertices
        // are spread over the whole number range and the gaps between its
        // records' first vertices grow; ranks follow space, so they do not.
        const IndexedMesh m = uneven_sphere(48);
        const Hierarchy h = make_hierarchy(m, 3);
        auto encode = [&](int cell_bits, std::size_t tile) {
            stream::WriteOptions wo = quantized(14, 4096, cell_bits);
            wo.tile_vertices = tile;
            return stream::encode(h, wo);
        };
        const std::string numbers = encode(0, 0), ranks = encode(3, 0);
        const std::string numbers_tiled = encode(0, 512), ranks_tiled = encode(3, 512);
        for (const std::string* s : {&ranks, &ranks_tiled})
        {
            const stream::Decoder d = decode(*s, s->size());
            REQUIRE(d.complete());
            CHECK(d.info().cell_bits == 3);
            CHECK(test::canonical(d.mesh().to_indexed()) == test::canonical(snapped(m, d.info().quantization)));
            for (std::size_t k = 0; k < h.levels.size(); ++k)
                CHECK(test::canonical(decode(*s, s->size(), std::uint16_t(k)).mesh().to_indexed()) ==
                      test::canonical(snapped(extract_level(h, k), d.info().quantization)));
        }
        const double tiled_cost_numbers = double(numbers_tiled.size()) / double(numbers.size());
        const double tiled_cost_ranks = double(ranks_tiled.size()) / double(ranks.size());
        MESSAGE(m.n_vertices() << "-vertex sphere, 14 bits: by number " << numbers.size() << " B, tiles of 512 "
                               << numbers_tiled.size() << " B (" << tiled_cost_numbers << "x); by rank in 8^3 cells "
                               << ranks.size() << " B, tiles " << ranks_tiled.size() << " B (" << tiled_cost_ranks
                               << "x)");
        CHECK(ranks.size() <= numbers.size() * 1.01);
        CHECK(tiled_cost_ranks <= 1.06); // measured 1.049
        CHECK(tiled_cost_ranks < tiled_cost_numbers - 0.02);
    }
}
