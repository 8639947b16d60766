// Refinement records (stream/records.h) below the stream: the order a
// mirrored split's left wing is coded in, and the swap that makes the nearer
// wing the left one. Streams round-trip whatever order the writer and reader
// agree on, so only a direct check shows that the order is by distance and
// that a swapped split still decodes to the writer's mesh.

#include "stream/bits.h"
#include "stream/records.h"
#include "tests/replay_mesh_on_grid.h"
#include "tools/generators/generators.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <random>
#include <tuple>
#include <vector>

using namespace meshres;
using namespace meshres::stream;
using namespace meshres::stream::detail;

namespace {

ReplayMesh replay_mesh(const IndexedMesh& in, int bits)
{
    return quantized_replay_mesh(in, bits, SplitPrediction::mirror);
}

// Squared distance from a to b as the stream compares it: in grid steps,
// without the low bits of grids finer than 20 bits; lossless, f64 of the
// f32 positions rounded to f32 (the bits of a non-negative float order as it).
std::uint64_t distance_key(const ReplayMesh& m, Vertex a, Vertex b)
{
    const VertexPos p = m.position(a), q = m.position(b);
    if (m.quantized())
    {
        std::uint64_t d = 0;
        for (int k = 0; k < 3; ++k)
        {
            const std::int64_t x = std::int64_t(q.q[k]) - p.q[k];
            d += std::uint64_t(x * x);
        }
        return d >> (2 * std::max(0, m.quantization().bits - 20));
    }
    double d = 0;
    for (int k = 0; k < 3; ++k)
    {
        const double x = double(q.p[k]) - double(p.p[k]);
        d += x * x;
    }
    return std::bit_cast<std::uint32_t>(float(d));
}

// A bumpy 6-frequency sphere on a grid of `bits` (lossless for 0): rings of
// many shapes.
ReplayMesh bumpy_sphere(int bits)
{
    gen::SphereOptions so;
    so.frequency = 6;
    so.bump_amplitude = 0.2f;
    return replay_mesh(gen::make_sphere(so), bits);
}

// A flat fan: a centre and `n` neighbours on a circle, neighbour i at
// radius radius_of(i).
IndexedMesh fan(int n, double (*radius_of)(int))
{
    IndexedMesh m;
    m.positions.push_back(Eigen::Vector3f(0, 0, 0));
    for (int i = 0; i < n; ++i)
    {
        const double a = 6.283185307179586 * i / n, r = radius_of(i);
        m.positions.push_back(Eigen::Vector3f(float(r * std::cos(a)), float(r * std::sin(a)), 0));
    }
    for (int i = 0; i < n; ++i)
        m.triangles.push_back({0u, std::uint32_t(1 + i), std::uint32_t(1 + (i + 1) % n)});
    return m;
}

// The same vertices at the same grid positions, and as many faces.
bool same(const ReplayMesh& a, const ReplayMesh& b)
{
    if (a.next_id() != b.next_id() || a.mesh().faces_size() != b.mesh().faces_size())
        return false;
    for (std::uint32_t v = 0; v < a.next_id(); ++v)
        if (a.position(Vertex(v)).q != b.position(Vertex(v)).q || a.position(Vertex(v)).p != b.position(Vertex(v)).p)
            return false;
    return true;
}

std::string varint(std::uint64_t v)
{
    std::string s;
    put_varint(s, v);
    return s;
}

// Opens `sections` (holding `count` records) on `reader` and applies the
// first record; the reason it is refused, or "" when it applies. A refused
// record must leave the mesh as it was.
std::string refusal(ReplayMesh reader, const std::vector<std::string>& sections, std::uint32_t count = 1)
{
    const ReplayMesh before = reader;
    RecordDecoder dec;
    std::string why;
    if (!dec.open(sections, count, reader.quantization(), reader.coding(), why))
        return why;
    if (dec.apply(reader, nullptr, why))
        return "";
    CHECK(same(reader, before));
    return why;
}

} // namespace

TEST_SUITE("stream")
{
    TEST_CASE("bucket coding: a byte of bit length and the bit below the leading one, the rest raw")
    {
        // FORMAT.md "Common codings": v < 2 is its own byte; else 2 (b − 1) +
        // the bit below the leading one, then b − 2 raw bits.
        std::vector<std::uint64_t> values = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 255, 256, 1u << 20, (1ull << 40) - 1};
        std::mt19937_64 rng(3);
        for (int i = 0; i < 2000; ++i)
            values.push_back(rng() >> (24 + rng() % 40)); // bit lengths 0..40
        std::string buckets;
        BitWriter raw;
        std::size_t raw_bits = 0;
        for (const std::uint64_t v : values)
        {
            put_bucket(buckets, raw, v);
            const unsigned b = unsigned(std::bit_width(v));
            raw_bits += b >= 3 ? b - 2 : 0;
            CHECK(bucket_raw_bits(std::uint8_t(buckets.back())) == (b >= 3 ? b - 2 : 0));
        }
        const std::string bits = raw.take();
        CHECK(bits.size() == (raw_bits + 7) / 8);
        const std::uint8_t first[] = {0, 1, 2, 3, 4, 4, 5, 5, 6, 7};
        CHECK(std::memcmp(buckets.data(), first, sizeof first) == 0);
        ByteCursor cur{reinterpret_cast<const std::uint8_t*>(buckets.data()),
                       reinterpret_cast<const std::uint8_t*>(buckets.data()) + buckets.size(), true};
        BitReader in(reinterpret_cast<const std::uint8_t*>(bits.data()), bits.size());
        std::size_t wrong = 0;
        for (const std::uint64_t v : values)
            wrong += get_bucket(cur, in, kMaxBucket) != v;
        CHECK(wrong == 0);
        CHECK((cur.ok && in.ok && cur.at_end()));
        // A byte whose bit length is above the field's bound is corrupt.
        const std::uint8_t big[] = {std::uint8_t(2 * (16 - 1))}; // bit length 16
        ByteCursor c16{big, big + 1, true};
        BitReader none(nullptr, 0);
        get_bucket(c16, none, 15);
        CHECK_FALSE(c16.ok);
    }

    TEST_CASE("wings by distance: at_rank inverts rank_of, in the order of distance then ring index")
    {
        for (const int bits : {0, 8, 14, 30})
        {
            CAPTURE(bits);
            ReplayMesh m = bumpy_sphere(bits);
            WingsByDistance w;
            int rings = 0;
            for (std::uint32_t v = 0; v < m.mesh().vertices_size(); ++v)
            {
                const auto ring = m.ring(Vertex(v));
                REQUIRE(w.load(m, Vertex(v), ring));
                std::vector<std::tuple<std::uint64_t, int>> want;
                for (int i = 0; i < int(ring.size()); ++i)
                    want.emplace_back(distance_key(m, Vertex(v), m.mesh().to_vertex(ring[std::size_t(i)])), i);
                std::sort(want.begin(), want.end());
                for (std::size_t r = 0; r < want.size(); ++r)
                {
                    const int i = std::get<1>(want[r]);
                    REQUIRE(w.rank_of(i) == r);
                    REQUIRE(w.at_rank(r) == i);
                    // The reader's one-pass search for the usual ranks.
                    REQUIRE(WingsByDistance::nearest(m, Vertex(v), ring, r) ==
                            (r < WingsByDistance::kFewRanks ? i : -1));
                }
                CHECK(w.at_rank(ring.size()) == -1);
                CHECK(WingsByDistance::nearest(m, Vertex(v), ring) == std::get<1>(want[0]));
                ++rings;
            }
            CHECK(rings == int(m.mesh().vertices_size()));
        }
        // Equal distances: the ring index decides (a lossless square fan).
        IndexedMesh square;
        square.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
        square.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 1}};
        ReplayMesh flat = replay_mesh(square, 0);
        const auto ring = flat.ring(Vertex(0));
        WingsByDistance w;
        REQUIRE(w.load(flat, Vertex(0), ring));
        for (std::size_t r = 0; r < ring.size(); ++r)
        {
            CHECK(w.at_rank(r) == int(r));
            CHECK(WingsByDistance::nearest(flat, Vertex(0), ring, r) == int(r));
        }
    }

    TEST_CASE("right wings by opposition: ranked by distance from the point opposite the left wing, at half its "
              "distance")
    {
        // The key written out: |2 (p_i − k) + (p_left − k)|², on the grid
        // without the low bits of grids finer than 19 bits; lossless, as f32.
        auto opposite_key = [](const ReplayMesh& m, Vertex k, Vertex left, Vertex v) -> std::uint64_t {
            const VertexPos c = m.position(k), l = m.position(left), p = m.position(v);
            if (m.quantized())
            {
                const unsigned shift = unsigned(std::max(0, m.quantization().bits - 19));
                std::uint64_t d = 0;
                for (int a = 0; a < 3; ++a)
                {
                    const std::int64_t x = (2 * (p.q[a] - c.q[a]) + (l.q[a] - c.q[a])) >> shift;
                    d += std::uint64_t(x * x);
                }
                return d;
            }
            double d = 0;
            for (int a = 0; a < 3; ++a)
            {
                const double x = 2.0 * (double(p.p[a]) - double(c.p[a])) + (double(l.p[a]) - double(c.p[a]));
                d += x * x;
            }
            return std::bit_cast<std::uint32_t>(float(d));
        };
        for (const int bits : {0, 8, 14, 30})
        {
            CAPTURE(bits);
            ReplayMesh m = bumpy_sphere(bits);
            WingsByDistance w;
            for (std::uint32_t v = 0; v < m.mesh().vertices_size(); ++v)
            {
                const auto ring = m.ring(Vertex(v));
                const int n = int(ring.size());
                for (int left = 0; left < n; ++left)
                {
                    REQUIRE(w.load_opposite(m, Vertex(v), ring, left));
                    std::vector<std::tuple<std::uint64_t, int>> want;
                    const Vertex lv = m.mesh().to_vertex(ring[std::size_t(left)]);
                    for (int i = 0; i < n; ++i)
                        if (i != left)
                            want.emplace_back(opposite_key(m, Vertex(v), lv, m.mesh().to_vertex(ring[std::size_t(i)])), i);
                    std::sort(want.begin(), want.end());
                    for (std::size_t r = 0; r < want.size(); ++r)
                    {
                        const int i = std::get<1>(want[r]);
                        REQUIRE(w.rank_of(i) == r);
                        REQUIRE(w.at_rank(r) == i);
                        REQUIRE(WingsByDistance::opposite(m, Vertex(v), ring, left, r) ==
                                (r < WingsByDistance::kFewRanks ? i : -1));
                    }
                    CHECK(w.at_rank(want.size()) == -1);
                    CHECK(WingsByDistance::opposite(m, Vertex(v), ring, left, want.size()) == -1);
                }
            }
        }
        // A hexagon stretched along the x axis, as an equation-4 collapse
        // leaves it: the neighbours across the axis are nearest, and the one
        // opposite the left wing is the right wing, of rank 0.
        const IndexedMesh hex = fan(6, [](int i) { return i == 0 || i == 3 ? 1.6 : 1.0; });
        ReplayMesh flat = replay_mesh(hex, 14);
        const auto ring = flat.ring(Vertex(0));
        auto index_of = [&](std::uint32_t base_vertex) {
            for (std::size_t i = 0; i < ring.size(); ++i)
                if (flat.mesh().to_vertex(ring[i]).idx == base_vertex)
                    return int(i);
            return -1;
        };
        for (const auto& wings : {std::pair{2u, 5u}, std::pair{3u, 6u}, std::pair{5u, 2u}})
            CHECK(WingsByDistance::opposite(flat, Vertex(0), ring, index_of(wings.first), 0) == index_of(wings.second));
    }

    TEST_CASE("a mirrored split is coded with its nearer wing on the left, swapped if need be, and decodes to the "
              "writer's mesh")
    {
        // Of a hexagon fan's neighbours, base vertex 1 is the nearest and
        // vertex 4, across, the next: the wings of a collapse along the axis
        // between them.
        const IndexedMesh hex = fan(6, [](int i) { return i == 0 ? 0.5 : i == 3 ? 0.6 : 1.0; });
        for (const int bits : {0, 14})
            for (const bool nearer_right : {false, true})
            {
                CAPTURE(bits);
                CAPTURE(nearer_right);
                ReplayMesh writer = replay_mesh(hex, bits), reader = replay_mesh(hex, bits);
                const Vertex wl(nearer_right ? 4 : 1), wr(nearer_right ? 1 : 4);
                const Eigen::Vector3f new_pos(0.0f, -0.3f, 0.01f), kept_pos(0.0f, 0.3f, -0.01f);
                RecordEncoder enc;
                const bool swapped = enc.split(writer, Vertex(0), wl, wr, new_pos, kept_pos);
                CHECK(swapped == nearer_right);
                const auto sections = enc.take();
                REQUIRE(sections[kSecWingLeft].size() == 1);
                CHECK(sections[kSecWingLeft][0] == 0); // the nearest neighbour
                RecordDecoder dec;
                std::string why;
                REQUIRE(dec.open(sections, 1, writer.quantization(), writer.coding(), why));
                REQUIRE_MESSAGE(dec.apply(reader, nullptr, why), why);
                CHECK(dec.consumed_exactly());
                // The same mesh, vertex for vertex: the reader numbers as the writer did.
                REQUIRE(reader.mesh().vertices_size() == writer.mesh().vertices_size());
                for (std::uint32_t v = 0; v < writer.mesh().vertices_size(); ++v)
                {
                    const VertexPos a = writer.position(Vertex(v)), b = reader.position(Vertex(v));
                    CHECK(std::memcmp(writer.mesh().position(Vertex(v)).data(), reader.mesh().position(Vertex(v)).data(),
                                      sizeof(float) * 3) == 0);
                    CHECK(a.q == b.q);
                }
                auto faces = [](const ReplayMesh& r) {
                    std::vector<std::array<std::uint32_t, 3>> out;
                    for (std::uint32_t f = 0; f < r.mesh().faces_size(); ++f)
                    {
                        Vertex t[3];
                        r.mesh().face_vertices(Face(f), t);
                        out.push_back({t[0].idx, t[1].idx, t[2].idx});
                    }
                    return out;
                };
                const auto fw = faces(writer), fr = faces(reader);
                CHECK(fw == fr);
                // Swapped, kept (vertex 0) ends where the removed vertex was.
                const VertexPos at_kept = writer.position(Vertex(0));
                const VertexPos want = writer.storable(swapped ? new_pos : kept_pos);
                CHECK(at_kept.q == want.q);
                CHECK(std::memcmp(writer.mesh().position(Vertex(0)).data(), want.p.data(), sizeof(float) * 3) == 0);
            }
    }

    TEST_CASE("a mirrored split whose kept vertex decodes off the grid is refused, and the mesh stays as it was")
    {
        // RecordDecoder::apply's contract: on false the mesh is unchanged, here
        // for the last field of a split, which only its prediction checks.
        const IndexedMesh hex = fan(6, [](int i) { return i == 0 ? 0.5 : i == 3 ? 0.6 : 1.0; });
        const Eigen::Vector3f new_pos(0.0f, -0.3f, 0.01f), kept_pos(0.0f, 0.3f, -0.01f);
        ReplayMesh writer = replay_mesh(hex, 14);
        RecordEncoder enc;
        enc.split(writer, Vertex(0), Vertex(1), Vertex(4), new_pos, kept_pos);
        const auto good = enc.take();
        auto state = [](const ReplayMesh& r) {
            std::vector<std::array<std::int64_t, 3>> pos;
            for (std::uint32_t v = 0; v < r.next_id(); ++v)
                if (r.is_live(v))
                    pos.push_back({r.position(Vertex(v)).q[0], r.position(Vertex(v)).q[1], r.position(Vertex(v)).q[2]});
            std::vector<std::array<std::uint32_t, 3>> faces;
            for (std::uint32_t f = 0; f < r.mesh().faces_size(); ++f)
                if (!r.mesh().is_deleted(Face(f)))
                {
                    Vertex t[3];
                    r.mesh().face_vertices(Face(f), t);
                    std::array<std::uint32_t, 3> a = {t[0].idx, t[1].idx, t[2].idx};
                    std::rotate(a.begin(), std::min_element(a.begin(), a.end()), a.end());
                    faces.push_back(a);
                }
            std::sort(faces.begin(), faces.end());
            return std::tuple(r.next_id(), pos, faces);
        };
        for (const bool with_journal : {false, true})
        {
            CAPTURE(with_journal);
            ReplayMesh reader = replay_mesh(hex, 14);
            // The same record with k's residuals 20,000 grid steps off on every axis.
            std::vector<std::string> bad(kRefinementSections);
            bad[kSecTypes] = good[kSecTypes];
            bad[kSecWingLeft] = good[kSecWingLeft];
            bad[kSecWingRight] = good[kSecWingRight];
            BitWriter raw;
            put_bucket(bad[kSecCenters], raw, reader.cells().rank(0));
            put_bucket(bad[kSecNewPos], raw, 0);
            put_bucket(bad[kSecNewPos], raw, 0);
            put_bucket(bad[kSecAlongNormal], raw, 0);
            for (int k = 0; k < 3; ++k)
                put_bucket(bad[kSecKeptPos], raw, 2 * 20000); // zigzag of +20,000
            bad[kSecRawBits] = raw.take();
            const auto before = state(reader);
            std::vector<UndoEntry> journal;
            RecordDecoder dec;
            std::string why;
            REQUIRE(dec.open(bad, 1, reader.quantization(), reader.coding(), why));
            CHECK_FALSE(dec.apply(reader, with_journal ? &journal : nullptr, why));
            CHECK(why.find("out of range") != std::string::npos);
            CHECK(journal.empty());
            CHECK(state(reader) == before);
            // And it still takes the writer's record, to the writer's mesh.
            RecordDecoder ok;
            REQUIRE(ok.open(good, 1, reader.quantization(), reader.coding(), why));
            REQUIRE_MESSAGE(ok.apply(reader, with_journal ? &journal : nullptr, why), why);
            CHECK(journal.size() == (with_journal ? 1u : 0u));
            CHECK(state(reader) == state(writer));
        }
    }

    TEST_CASE("each record rule of the reader refuses a crafted record by name, and the mesh stays as it was")
    {
        // FORMAT.md "Reader rules": with checksums made valid, only these
        // checks stand between crafted fields and the mesh. Each case
        // changes one field of a record that applies.
        const IndexedMesh hex = fan(6, [](int i) { return i == 0 ? 0.5 : i == 3 ? 0.6 : 1.0; });
        auto split = [&](SplitPrediction prediction) {
            ReplayMesh w = quantized_replay_mesh(hex, 14, prediction);
            RecordEncoder enc;
            enc.split(w, Vertex(0), Vertex(1), Vertex(4), Eigen::Vector3f(0.0f, -0.3f, 0.01f),
                      Eigen::Vector3f(0.0f, 0.3f, -0.01f));
            return enc.take();
        };
        const auto mirrored = split(SplitPrediction::mirror), modes = split(SplitPrediction::per_split);
        const ReplayMesh mirror_reader = replay_mesh(hex, 14), modes_reader = quantized_replay_mesh(hex, 14);
        REQUIRE(refusal(mirror_reader, mirrored) == "");
        REQUIRE(refusal(modes_reader, modes) == "");
        const std::uint64_t n = 6; // the centre's ring
        auto with = [](std::vector<std::string> s, unsigned section, std::string bytes) {
            s[section] = std::move(bytes);
            return s;
        };
        // wings (an interior split, its right wing by offset in the ring)
        CHECK(refusal(mirror_reader, with(mirrored, kSecWingLeft, varint(n + 1))) == "vertex split: bad left wing");
        CHECK(refusal(mirror_reader, with(with(mirrored, kSecWingLeft, varint(n)), kSecWingRight, varint(0))) ==
              "vertex split: a boundary side on an interior vertex");
        CHECK(refusal(mirror_reader, with(mirrored, kSecWingRight, varint(7))) == "vertex split: bad right wing");
        CHECK(refusal(mirror_reader, with(mirrored, kSecWingRight, varint(1ull << 40))) == "vertex split: bad right wing");
        // right wings by opposition (header flag bit 3): ranks among the other n - 1
        {
            auto opposition_mesh = [&] {
                ReplayMesh m = quantized_replay_mesh(hex, 14, SplitPrediction::mirror);
                RecordCoding c = m.coding();
                c.right_wing_by_opposition = true;
                IndexedMesh base = hex;
                std::vector<GridPoint> grid;
                for (Eigen::Vector3f& p : base.positions)
                {
                    grid.push_back(m.quantization().to_grid(p));
                    p = m.quantization().snap(p);
                }
                m.reset(base, grid, m.quantization(), c);
                return m;
            };
            ReplayMesh w = opposition_mesh();
            REQUIRE(w.coding().right_wing_by_opposition);
            RecordEncoder enc;
            enc.split(w, Vertex(0), Vertex(1), Vertex(4), Eigen::Vector3f(0.0f, -0.3f, 0.01f),
                      Eigen::Vector3f(0.0f, 0.3f, -0.01f));
            const auto good = enc.take();
            REQUIRE(refusal(opposition_mesh(), good) == "");
            CHECK(refusal(opposition_mesh(), with(good, kSecWingRight, varint(n))) == "vertex split: bad right wing");
            CHECK(refusal(opposition_mesh(), with(good, kSecWingRight, varint(n + 40))) ==
                  "vertex split: bad right wing"); // past the one-pass ranks
        }
        // the kept-vertex mode byte of a stream with split modes (0..2)
        {
            std::vector<std::string> bad = modes;
            REQUIRE(!bad[kSecKeptPos].empty());
            bad[kSecKeptPos][0] = char(3);
            CHECK(refusal(modes_reader, bad) == "vertex split: bad kept-vertex mode");
        }
        // fields cut short
        CHECK(refusal(mirror_reader, with(mirrored, kSecWingLeft, "")) == "truncated or corrupt record fields");
        CHECK(refusal(mirror_reader, with(mirrored, kSecNewPos, mirrored[kSecNewPos].substr(1))) ==
              "truncated or corrupt record fields");
        REQUIRE(!mirrored[kSecRawBits].empty());
        CHECK(refusal(mirror_reader, with(mirrored, kSecRawBits, "")) == "truncated raw bits");
        // the section table
        CHECK(refusal(mirror_reader, std::vector<std::string>(mirrored.begin(), mirrored.end() - 1)) ==
              "unexpected section count");
        CHECK(refusal(mirror_reader, mirrored, 2) == "record count does not match the sections");
        // ring indices of a collapse and a flip
        for (const bool flip : {false, true})
        {
            CAPTURE(flip);
            ReplayMesh w = replay_mesh(hex, 14);
            RecordEncoder enc;
            if (flip)
                enc.flip(w, Vertex(0), Vertex(2));
            else
                enc.collapse(w, Vertex(2), Vertex(0));
            const auto good = enc.take();
            REQUIRE(refusal(mirror_reader, good) == "");
            CHECK(refusal(mirror_reader, with(good, kSecRingOther, varint(n))) ==
                  (flip ? "flip does not fit the mesh" : "collapse does not fit the mesh"));
        }
        // ranks: beyond the vertex numbers, and beyond any mesh. A move to
        // where the vertex is has no residual bits, so the rank's raw bits
        // are the only ones and the rank can be coded anew.
        {
            ReplayMesh w = replay_mesh(hex, 0); // lossless: ranks are vertex numbers
            RecordEncoder enc;
            enc.move(w, Vertex(6), hex.positions[6]);
            const auto good = enc.take();
            REQUIRE(refusal(replay_mesh(hex, 0), good) == "");
            const IndexedMesh square = fan(4, [](int) { return 1.0; }); // 5 vertices
            CHECK(refusal(replay_mesh(square, 0), good) == "a record names a vertex the mesh does not have");
            auto ranked = [&](std::uint64_t rank) { // the record starting a run at `rank`
                std::vector<std::string> r = good;
                r[kSecTypes][0] = char(std::uint8_t(r[kSecTypes][0]) | kRunStart);
                r[kSecCenters].clear();
                BitWriter raw;
                put_bucket(r[kSecCenters], raw, rank);
                r[kSecRawBits] = raw.take();
                return r;
            };
            REQUIRE(refusal(replay_mesh(hex, 0), ranked(6)) == "");
            CHECK(refusal(replay_mesh(hex, 0), ranked(0xffffffffu)) == "bad vertex rank"); // no vertex can have it
        }
    }

    TEST_CASE("a bad record after a good one: the good one applies, and the bad one fails on its own turn")
    {
        // apply() reads the next record's fields ahead (to prefetch its
        // ring): an error in them must still belong to that record.
        const IndexedMesh hex = fan(6, [](int i) { return i == 0 ? 0.5 : i == 3 ? 0.6 : 1.0; });
        ReplayMesh writer = replay_mesh(hex, 14);
        RecordEncoder enc;
        enc.split(writer, Vertex(0), Vertex(1), Vertex(4), Eigen::Vector3f(0.0f, -0.3f, 0.01f),
                  Eigen::Vector3f(0.0f, 0.3f, -0.01f));
        ReplayMesh after_split = writer;
        enc.move(writer, Vertex(2), Eigen::Vector3f(0.9f, 0.1f, 0.05f));
        auto sections = enc.take();
        REQUIRE(sections[kSecTypes].size() == 2);
        sections[kSecTypes][1] = char(0x7e); // no such record type
        for (const bool skip_first : {false, true})
        {
            CAPTURE(skip_first);
            ReplayMesh reader = skip_first ? after_split : replay_mesh(hex, 14);
            RecordDecoder dec;
            std::string why;
            REQUIRE(dec.open(sections, 2, reader.quantization(), reader.coding(), why));
            if (skip_first)
                REQUIRE_MESSAGE(dec.skip(why), why);
            else
                REQUIRE_MESSAGE(dec.apply(reader, nullptr, why), why);
            CHECK(dec.remaining() == 1);
            CHECK(same(reader, after_split));
            CHECK_FALSE(dec.apply(reader, nullptr, why));
            CHECK(why.find("unknown record type") != std::string::npos);
            CHECK(same(reader, after_split));
        }
    }
}
