// VertexCells, the order records name their first vertex in: ranks and
// their inverse against a brute-force model, through additions, undone
// additions and queries in the orders a reader makes them (increasing with
// small gaps, and jumps either way).

#include "stream/vertex_cells.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

using meshres::stream::detail::VertexCells;

namespace {

// (cell, vertex number) of every number given out, sorted: a rank is an index.
struct Model
{
    std::vector<std::uint32_t> cell; // per vertex number
    std::vector<std::pair<std::uint32_t, std::uint32_t>> order;
    void push(std::uint32_t c)
    {
        const std::pair<std::uint32_t, std::uint32_t> e{c, std::uint32_t(cell.size())};
        cell.push_back(c);
        order.insert(std::lower_bound(order.begin(), order.end(), e), e);
    }
    void pop()
    {
        const std::pair<std::uint32_t, std::uint32_t> e{cell.back(), std::uint32_t(cell.size() - 1)};
        order.erase(std::lower_bound(order.begin(), order.end(), e));
        cell.pop_back();
    }
    const std::vector<std::pair<std::uint32_t, std::uint32_t>>& sorted() const { return order; }
};

std::uint32_t morton(std::uint32_t x, std::uint32_t y, std::uint32_t z)
{
    std::uint32_t c = 0;
    for (unsigned b = 0; b < VertexCells::kMaxBits; ++b)
        c |= (((x >> b) & 1u) << (3 * b)) | (((y >> b) & 1u) << (3 * b + 1)) | (((z >> b) & 1u) << (3 * b + 2));
    return c;
}

// Every rank, asked in increasing order, then in a shuffled order, and one past the end.
void check_all(const VertexCells& cells, const Model& model, std::mt19937_64& rng)
{
    const auto& s = model.sorted();
    REQUIRE(cells.size() == s.size());
    for (std::uint32_t r = 0; r < s.size(); ++r)
    {
        REQUIRE(cells.at(r) == s[r].second);
        REQUIRE(cells.rank(s[r].second) == r);
    }
    std::vector<std::uint32_t> order(s.size());
    for (std::uint32_t r = 0; r < s.size(); ++r)
        order[r] = r;
    std::shuffle(order.begin(), order.end(), rng);
    for (const std::uint32_t r : order)
        REQUIRE(cells.at(r) == s[r].second);
    CHECK(cells.at(s.size()) == 0xffffffffu);
    CHECK(cells.at(std::uint64_t(1) << 40) == 0xffffffffu);
}

} // namespace

TEST_SUITE("stream")
{
    TEST_CASE("vertex cells: ranks in (cell, number) order through splits, undone splits and jumps")
    {
        std::mt19937_64 rng(11);
        for (const unsigned bits : {0u, 1u, 3u, 5u})
        {
            CAPTURE(bits);
            const unsigned grid_bits = 10;
            // Base points clustered in a few places, so that most cells stay empty.
            std::vector<std::array<std::int32_t, 3>> grid;
            Model model;
            for (int i = 0; i < 300; ++i)
            {
                const std::int32_t cx = std::int32_t(rng() % 3) * 400, cy = std::int32_t(rng() % 2) * 1000;
                std::array<std::int32_t, 3> p{cx + std::int32_t(rng() % 60), cy + std::int32_t(rng() % 23),
                                              std::int32_t(rng() % 1024)};
                grid.push_back(p);
                const unsigned shift = grid_bits - bits;
                model.push(bits == 0 ? 0
                                     : morton(std::uint32_t(p[0]) >> shift, std::uint32_t(p[1]) >> shift,
                                              std::uint32_t(p[2]) >> shift));
            }
            VertexCells cells;
            cells.reset(std::uint32_t(grid.size()), bits, grid_bits, grid);
            cells.reserve(500);
            check_all(cells, model, rng);
            for (int round = 0; round < 40; ++round)
            {
                // A wave: increasing ranks with small gaps, each maybe splitting.
                std::uint64_t r = rng() % 8;
                while (r < cells.size())
                {
                    const std::uint32_t v = cells.at(r);
                    REQUIRE(v == model.sorted()[r].second);
                    if (rng() % 2)
                    {
                        // Mostly in v's cell, as a split of v; sometimes in any
                        // cell, before or after the last answer's.
                        const std::uint32_t nv = cells.size();
                        const std::uint32_t like = rng() % 4 ? v : std::uint32_t(rng() % nv);
                        cells.add(nv, like);
                        model.push(model.cell[like]);
                        r = cells.rank(v); // one more when nv went into an earlier cell
                    }
                    r += 1 + rng() % 9;
                }
                // Undo some of the last additions, interleaved with queries near the end.
                const int undo = int(rng() % 12);
                for (int u = 0; u < undo && cells.size() > grid.size(); ++u)
                {
                    // The last answer is the number about to go, or any other.
                    const std::uint32_t last = cells.size() - 1;
                    const std::uint32_t x = u % 2 ? cells.rank(last) : std::uint32_t(rng() % cells.size());
                    const std::uint32_t before = cells.at(x);
                    cells.remove_last(last);
                    model.pop();
                    // Sometimes more go before the next question (undoing several
                    // splits of one cell under the last answer).
                    for (int more = int(rng() % 3); more > 0 && cells.size() > grid.size(); --more)
                    {
                        cells.remove_last(cells.size() - 1);
                        model.pop();
                    }
                    if (x >= cells.size())
                        continue;
                    const auto& s = model.sorted();
                    for (std::uint32_t y = x; y < std::min<std::uint32_t>(x + 3, cells.size()); ++y)
                        CHECK(cells.at(y) == s[y].second);
                    if (before < cells.size())
                        CHECK(cells.rank(before) == std::uint32_t(std::lower_bound(s.begin(), s.end(), std::make_pair(model.cell[before], before)) - s.begin()));
                }
                if (round % 10 == 9)
                    check_all(cells, model, rng);
            }
            check_all(cells, model, rng);
            MESSAGE(bits << " cell bits: " << cells.size() << " vertices in " << cells.cells() << " cells");
            // Misuse is a logic error, not silent corruption.
            CHECK_THROWS_AS(cells.add(cells.size() + 1, 0), std::logic_error);
            CHECK_THROWS_AS(cells.add(cells.size(), cells.size()), std::logic_error);
            CHECK_THROWS_AS(cells.remove_last(0), std::logic_error);
        }
        VertexCells bad;
        const std::vector<std::array<std::int32_t, 3>> one{{0, 0, 0}};
        CHECK_THROWS_AS(bad.reset(1, 6, 10, one), std::logic_error);  // more than kMaxBits
        CHECK_THROWS_AS(bad.reset(1, 5, 4, one), std::logic_error);   // cells finer than the grid
        CHECK_THROWS_AS(bad.reset(2, 3, 10, one), std::logic_error);  // a grid point per base vertex
        const std::vector<std::array<std::int32_t, 3>> off{{16, 0, 0}, {0, -1, 0}};
        CHECK_THROWS_AS(bad.reset(1, 3, 4, {off.data(), 1}), std::logic_error); // past 2^4
        CHECK_THROWS_AS(bad.reset(1, 3, 4, {off.data() + 1, 1}), std::logic_error); // negative
    }
}
