// Copyright meshres developers. MIT licence.
// Ranks of vertices in (cell, number) order: per-cell member lists for the
// vertex at a rank, and a Fenwick tree (Fenwick 1994) of the cell sizes for
// the ranks before a cell, both updated in O(log cells) as splits give out
// numbers and undone splits take them back.

#include "stream/vertex_cells.h"

#include <algorithm>
#include <bit>
#include <stdexcept>

namespace meshres::stream::detail {

namespace {

// Interleaves the bits of three 5-bit integers: x in bit 0 (Morton order).
std::uint32_t interleave(const std::array<std::uint32_t, 3>& c)
{
    std::uint32_t code = 0;
    for (unsigned b = 0; b < VertexCells::kMaxBits; ++b)
        for (unsigned k = 0; k < 3; ++k)
            code |= ((c[k] >> b) & 1u) << (3 * b + k);
    return code;
}

} // namespace

void VertexCells::reset(std::uint32_t vertices, unsigned cell_bits, unsigned grid_bits,
                        std::span<const std::array<std::int32_t, 3>> grid)
{
    if (cell_bits > kMaxBits || (cell_bits > 0 && (cell_bits > grid_bits || grid.size() != vertices)))
        throw std::logic_error("VertexCells: bad cell_bits or grid");
    bits_ = cell_bits;
    size_ = vertices;
    last_valid_ = false;
    cell_.clear();
    members_.clear();
    tree_.clear();
    if (bits_ == 0)
        return;
    const std::size_t n = std::size_t(1) << (3 * bits_);
    members_.assign(n, {});
    tree_.assign(n + 1, 0);
    top_ = std::uint32_t(std::bit_floor(n));
    cell_.resize(grid.size());
    for (std::uint32_t v = 0; v < grid.size(); ++v)
    {
        std::array<std::uint32_t, 3> c;
        for (int k = 0; k < 3; ++k)
        {
            if (grid[v][k] < 0 || (std::uint32_t(grid[v][k]) >> grid_bits) != 0)
                throw std::logic_error("VertexCells: a grid point off the grid");
            c[k] = std::uint32_t(grid[v][k]) >> (grid_bits - bits_);
        }
        const std::uint32_t code = interleave(c);
        cell_[v] = std::uint16_t(code);
        ++tree_[code + 1]; // sizes first: one allocation per cell
    }
    for (std::size_t c = 0; c < n; ++c)
        members_[c].reserve(tree_[c + 1]);
    for (std::uint32_t v = 0; v < grid.size(); ++v)
        members_[cell_[v]].push_back(v);
    // Linear-time construction from the sizes: each node passes its sum to its parent.
    for (std::size_t i = 1; i <= n; ++i)
    {
        const std::size_t parent = i + (i & (~i + 1));
        if (parent <= n)
            tree_[parent] += tree_[i];
    }
}

void VertexCells::count(std::uint32_t c, std::int32_t delta)
{
    for (std::size_t i = std::size_t(c) + 1; i < tree_.size(); i += i & (~i + 1))
        tree_[i] += std::uint32_t(delta);
}

void VertexCells::reserve(std::size_t more)
{
    if (bits_ == 0 || size_ == 0)
        return;
    cell_.reserve(size_ + more);
    const double per_vertex = double(more) / double(size_);
    for (auto& m : members_)
        if (!m.empty())
            m.reserve(m.size() + std::size_t(double(m.size()) * per_vertex) + 2);
}

void VertexCells::throw_not_next() { throw std::logic_error("VertexCells::add: not the next vertex number"); }

void VertexCells::add_to_cell(std::uint32_t v, std::uint32_t like)
{
    ++size_;
    const std::uint32_t c = cell_[like];
    cell_.push_back(std::uint16_t(c));
    members_[c].push_back(v);
    count(c, 1);
    if (c < last_cell_)
        ++last_rank_; // at the end of its cell: the last answer keeps its cell and index
}

void VertexCells::remove_last(std::uint32_t v)
{
    if (size_ == 0 || v != size_ - 1)
        throw std::logic_error("VertexCells::remove_last: not the last vertex number");
    --size_;
    if (bits_ == 0)
        return;
    const std::uint32_t c = cell_[v];
    members_[c].pop_back(); // v is the largest number, so the last of its cell
    // The last answer's place (cell, index) keeps its rank unless an
    // earlier cell shrank; a place at or past the new end of its cell means
    // nothing once more of the cell goes, so the next answer starts afresh.
    if (c < last_cell_)
        --last_rank_;
    else if (c == last_cell_ && members_[c].size() <= last_index_)
        last_valid_ = false;
    cell_.pop_back();
    count(c, -1);
}

std::uint32_t VertexCells::rank(std::uint32_t v) const
{
    if (bits_ == 0)
        return v;
    const auto& m = members_[cell_[v]];
    return prefix(cell_[v]) + std::uint32_t(std::lower_bound(m.begin(), m.end(), v) - m.begin());
}

std::uint32_t VertexCells::at_cells(std::uint64_t r) const
{
    if (last_valid_ && r >= last_rank_)
    {
        // Walk on through at most a few cells (empty ones included).
        std::uint64_t d = r - last_rank_;
        std::uint32_t c = last_cell_, k = last_index_;
        for (int step = 0; step < 8 && c < members_.size(); ++step)
        {
            const std::uint64_t left = members_[c].size() - k;
            if (d < left)
            {
                k += std::uint32_t(d);
                last_rank_ = r;
                last_cell_ = c;
                last_index_ = k;
                return members_[c][k];
            }
            d -= left;
            ++c;
            k = 0;
        }
    }
    // Descend the Fenwick tree to the last cell whose preceding cells hold at most r vertices.
    std::size_t pos = 0;
    std::uint64_t rest = r;
    for (std::size_t step = top_; step > 0; step >>= 1)
        if (pos + step < tree_.size() && tree_[pos + step] <= rest)
        {
            pos += step;
            rest -= tree_[pos];
        }
    last_valid_ = true;
    last_rank_ = r;
    last_cell_ = std::uint32_t(pos);
    last_index_ = std::uint32_t(rest);
    return members_[pos][std::size_t(rest)];
}

} // namespace meshres::stream::detail
