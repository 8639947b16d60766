// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Refinement records in the sections of a block (stream/FORMAT.md,
/// "Refinement records"): the writer's encoder and the reader's decoder.
/// Both code a record against the ReplayMesh state right before it, so
/// vertices other than a record's first are ring indices and positions are
/// residuals of predictions.

#include "stream/bits.h"
#include "stream/replay_mesh.h"

#include <span>
#include <string>
#include <vector>

namespace meshres::stream::detail {

/// The left wing of a *mirrored* interior vertex split by distance from its
/// kept vertex k (stream/FORMAT.md, "Wings"). An equation-4 collapse leaves
/// k near the midpoint of the collapsed edge, so k's ring is stretched along
/// that edge and the wings, across it, are mostly k's nearest neighbours.
/// Either wing may be called the left one (swapping them swaps what the new
/// vertex and k become: the same mesh, and the same cost of positions), so
/// the writer makes the nearer one the left one, whose rank by distance is
/// then mostly 0.
class WingsByDistance
{
public:
    /// Takes the squared distances from k of ring(k), as last computed.
    /// \returns false when the ring has 2^21 entries or more.
    bool load(const ReplayMesh& m, Vertex kept, std::span<const Halfedge> ring);
    /// The rank of a ring index by distance, then index.
    std::uint64_t rank_of(int ring_index) const;
    /// The ring index of that rank (after load()); -1 when out of range.
    int at_rank(std::uint64_t rank);
    /// Ranks below this are found by nearest(), in one pass.
    static constexpr std::uint64_t kFewRanks = 4;
    /// at_rank(rank) without load(), in one pass over ring(k); -1 when rank >=
    /// kFewRanks, rank >= the ring's size, or the ring has 2^21 entries or more.
    static int nearest(const ReplayMesh& m, Vertex kept, std::span<const Halfedge> ring, std::uint64_t rank = 0);

    /// As load(), for the right wing of a mirrored split whose left wing is
    /// ring index `left`: the other entries, by distance from the point
    /// opposite the left wing at half its distance from k (FORMAT.md, "Right
    /// wings by opposition"). rank_of() and at_rank() then rank those n − 1.
    bool load_opposite(const ReplayMesh& m, Vertex kept, std::span<const Halfedge> ring, int left);
    /// at_rank(rank) after load_opposite(), in one pass; -1 when rank >=
    /// kFewRanks or rank >= n − 1.
    static int opposite(const ReplayMesh& m, Vertex kept, std::span<const Halfedge> ring, int left,
                        std::uint64_t rank);

private:
    /// Per ring index i: distance key << 21 | i, so that keys are distinct
    /// and order by distance, then index. The distance key is below 2^42:
    /// quantized, the squared grid distance >> 2 max(0, bits - 20); lossless,
    /// the bits of the squared distance as f32.
    std::vector<std::uint64_t> keys_;    ///< n_ in use; only grows
    std::vector<std::uint64_t> scratch_; ///< at_rank()'s, as large
    int n_ = 0;
};

/// Codes records into the sections of one block, applying each to the mesh.
class RecordEncoder
{
public:
    RecordEncoder();

    /// The inverse of collapsing the new vertex into `kept` with wings wl, wr
    /// (invalid: boundary side). \throws InvalidArgument if it does not fit.
    /// \returns whether it swapped the roles (WingsByDistance): then `kept`
    /// ends where the removed vertex was (new_pos, with the fan it had), and
    /// the reader's new vertex is the builder's `kept`.
    bool split(ReplayMesh& m, Vertex kept, Vertex wl, Vertex wr, const Eigen::Vector3f& new_pos,
               const Eigen::Vector3f& kept_pos);
    /// Collapse of `removed` into its neighbour `into`. \throws InvalidArgument if not allowed.
    void collapse(ReplayMesh& m, Vertex removed, Vertex into);
    /// Flip of edge (a, b). \throws InvalidArgument if not allowed.
    void flip(ReplayMesh& m, Vertex a, Vertex b);
    void move(ReplayMesh& m, Vertex v, const Eigen::Vector3f& p);

    std::uint32_t count() const { return count_; }
    /// The block's sections (kRefinementSections of them); starts a new block.
    std::vector<std::string> take();

private:
    void put_head(const ReplayMesh& m, RecordType type, Vertex first);
    /// The index of the halfedge towards `other` in `ring`, a ring of `m`.
    /// \throws InvalidArgument when `other` is not in it.
    int ring_index(const ReplayMesh& m, std::span<const Halfedge> ring, Vertex other) const;
    /// Bucket codes three residuals. \throws InvalidArgument when one is out of range.
    void put_residuals(unsigned section, const ReplayMesh& m, const std::uint64_t r[3]);

    std::vector<std::string> sec_;
    BitWriter raw_;
    WingsByDistance wings_;
    std::uint32_t prev_rank_ = 0, count_ = 0;
    RecordType prev_type_ = RecordType::move;
};

/// Reads the records of one block. The sections must outlive it.
class RecordDecoder
{
public:
    /// Starts on a block's sections holding `count` records.
    /// \returns false (with `why`) if the sections cannot hold them.
    /// `quantization`: the stream's (residual range, along-normal section);
    /// `coding`: from the file header (record_coding()), as the ReplayMesh's.
    bool open(const std::vector<std::string>& sections, std::uint32_t count, const Quantization& quantization,
              const RecordCoding& coding, std::string& why);
    std::uint32_t remaining() const { return remaining_ + (has_ahead_ && ahead_ok_ ? 1u : 0u); }
    /// Decodes the next record, checks it against `m` and applies it,
    /// journalling its undo when `journal` is given. On false (`why` says
    /// what is wrong) the mesh is unchanged.
    bool apply(ReplayMesh& m, std::vector<UndoEntry>* journal, std::string& why);
    /// Passes over the next record: its fields do not depend on the mesh.
    bool skip(std::string& why);
    /// Whether the sections were consumed exactly (after the last record).
    bool consumed_exactly() const;

private:
    struct Fields
    {
        RecordType type;
        KeptVertex mode;
        std::uint64_t rank; ///< of the first vertex (VertexCells)
        std::uint64_t code[2];
        std::uint64_t res[6];
    };
    bool read(Fields& f, std::string& why);
    /// The next record's fields, read ahead by apply() so that the mesh
    /// can prefetch its ring (ReplayMesh::prefetch_ring); a read error
    /// is kept for the apply() or skip() of that record.
    bool take(Fields& f, std::string& why);
    Fields ahead_{};
    std::string ahead_why_;
    bool has_ahead_ = false, ahead_ok_ = false;

    ByteCursor sec_[kRefinementSections];
    BitReader raw_;
    WingsByDistance wings_;
    unsigned residual_bucket_ = 0;
    bool quantized_ = false; // positions' last buckets in kSecAlongNormal
    bool split_modes_ = false;
    bool kept_by_equation4_ = false; // the kept vertex's last bucket in kSecKeptPos
    bool right_wing_by_opposition_ = false;
    std::uint32_t remaining_ = 0;
    std::int64_t prev_rank_ = 0;
};

} // namespace meshres::stream::detail
