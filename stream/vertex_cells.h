// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The order in which refinement records name their first vertex
/// (stream/FORMAT.md, "Vertex order"). Vertex numbers follow the order the
/// vertices were made in, wave after wave, so the vertices of one region
/// are spread over the whole number range; records instead count vertices
/// cell by cell. A cell is a cube of the quantization grid (2^cell_bits per
/// axis, in Morton order); a base vertex lies in the cell of its grid point
/// and a vertex made by a split in its kept vertex's cell, for good. A
/// vertex's rank is its place in the order (cell, vertex number) among all
/// the numbers given out so far, removed vertices included. Gaps between
/// the ranks of a wave's records then code as compactly as gaps between
/// numbers did, and a writer that orders records region by region
/// (`build --tile-vertices`) keeps them small.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace meshres::stream::detail {

class VertexCells
{
public:
    /// The largest cell_bits a stream may declare: 2^15 cells.
    static constexpr unsigned kMaxBits = 5;

    /// Starts from the base vertices 0..vertices−1. cell_bits = 0: a single
    /// cell, ranks are the vertex numbers (and nothing is stored).
    /// \pre cell_bits <= kMaxBits; when cell_bits > 0, cell_bits <= grid_bits and
    ///      `grid` holds each base vertex's grid point, within [0, 2^grid_bits).
    /// \throws std::logic_error when these do not hold.
    void reset(std::uint32_t vertices, unsigned cell_bits, unsigned grid_bits,
               std::span<const std::array<std::int32_t, 3>> grid);

    unsigned cell_bits() const { return bits_; }
    /// The number of vertex numbers given out.
    std::uint32_t size() const { return size_; }

    /// Room for `more` numbers, shared among the cells by their sizes (a
    /// cell grows only by the splits of its members), so that replay does
    /// not grow each cell's list step by step.
    void reserve(std::size_t more);

    /// Gives out the next number, `v` == size(), in the cell of vertex `like`.
    /// \throws std::logic_error when v is not the next number.
    void add(std::uint32_t v, std::uint32_t like)
    {
        if (v != size_ || like >= size_)
            throw_not_next();
        if (bits_ == 0) // inline: every vertex split of replay comes here
            ++size_;
        else
            add_to_cell(v, like);
    }
    /// Takes back the last number given out (an undone split).
    /// \throws std::logic_error when v is not that number.
    void remove_last(std::uint32_t v);

    /// \pre v < size(). O(log cells + log of v's cell size): for writers.
    std::uint32_t rank(std::uint32_t v) const;
    /// The vertex of rank `r`, or 0xffffffff when r >= size(). Records ask
    /// for increasing ranks with small gaps, so it walks on from the last
    /// answer when it can (O(1)); else it descends the tree (O(log cells)).
    std::uint32_t at(std::uint64_t r) const
    {
        if (r >= size_)
            return 0xffffffffu;
        return bits_ == 0 ? std::uint32_t(r) : at_cells(r);
    }

    /// Cells in order, and the vertex numbers in each (increasing).
    std::size_t cells() const { return bits_ == 0 ? 1 : members_.size(); }
    std::uint32_t cell(std::uint32_t v) const { return bits_ == 0 ? 0 : cell_[v]; }
    /// \pre cell_bits() > 0
    std::span<const std::uint32_t> members(std::size_t c) const { return members_[c]; }

private:
    [[noreturn]] static void throw_not_next();
    void add_to_cell(std::uint32_t v, std::uint32_t like);
    std::uint32_t at_cells(std::uint64_t r) const;
    /// The number of vertices in the cells before c.
    std::uint32_t prefix(std::uint32_t c) const
    {
        std::uint32_t s = 0;
        for (std::uint32_t i = c; i > 0; i &= i - 1)
            s += tree_[i];
        return s;
    }
    void count(std::uint32_t c, std::int32_t delta);

    unsigned bits_ = 0;
    std::uint32_t size_ = 0;
    std::vector<std::uint16_t> cell_;               // per vertex number
    std::vector<std::vector<std::uint32_t>> members_;
    std::vector<std::uint32_t> tree_;               // Fenwick tree of the cell sizes, 1-based
    std::uint32_t top_ = 0;                         // highest power of two <= cells
    // The last answer of at(): rank, cell and index in it (valid unless
    // a removal before it; an addition before it moves the rank by one).
    mutable std::uint64_t last_rank_ = 0;
    mutable std::uint32_t last_cell_ = 0, last_index_ = 0;
    mutable bool last_valid_ = false;
};

} // namespace meshres::stream::detail
