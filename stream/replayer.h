// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Random access over a progressive stream in memory, in both directions:
/// a viewer steps to any record index (forwards by decoding, backwards by
/// undoing what it applied), or asks for a level, a resolution, a vertex or
/// face count, or an error bound. State k is the mesh after the first k
/// refinement records (state 0 is the base).

#include "stream/records.h"
#include "stream/replay_mesh.h"
#include "stream/stream.h"

#include <filesystem>
#include <string>
#include <vector>

namespace meshres::stream {

struct ReplayerOptions
{
    /// Keep what it takes to undo every applied record (32 bytes each), so
    /// that stepping backwards costs as much as the records it undoes.
    /// Without it, a backward step replays from the base.
    bool undo = true;
};

class Replayer
{
public:
    /// Indexes the blocks present and intact (headers and checksums; payloads
    /// are decoded when reached) and decodes the base. A truncated or corrupt
    /// block ends the index: the states before it stand (error() says why).
    /// \throws InputError when `bytes` hold no valid file header and base block.
    explicit Replayer(std::string bytes, std::string name = "stream", const ReplayerOptions& options = {});
    /// \throws InputError when the file cannot be read, or as above.
    static Replayer open(const std::filesystem::path& path, const ReplayerOptions& options = {});

    const StreamInfo& info() const { return info_; }
    /// The intact blocks, in stream order (the base first).
    const std::vector<BlockInfo>& blocks() const { return blocks_; }
    /// Records reachable: those of the intact blocks, up to the first record
    /// that did not fit the mesh (only in a crafted stream).
    std::uint64_t records_available() const { return available_; }
    /// Every block the header announces is present, intact and decodes.
    bool complete() const { return blocks_.size() == info_.blocks && error_.empty(); }
    /// Why the stream ends before what its header announces (empty if it does not).
    const std::string& error() const { return error_; }

    /// Records applied: the current state's index.
    std::uint64_t position() const { return position_; }
    const SurfaceMesh& mesh() const { return mesh_.mesh(); }
    IndexedMesh extract() const { return mesh_.mesh().to_indexed(); }
    /// Median edge length of the current state (the paper's resolution).
    double resolution() const;

    /// Moves to state `record`, forwards or backwards. \returns false when a
    /// record on the way does not fit the mesh or a block does not decode
    /// (the state is then the last good one before it, and error() says
    /// why), or when `record` is beyond records_available() (the state is
    /// then the last one present; error() is unchanged).
    bool step_to(std::uint64_t record);

    /// The seeks return the state they reach (position()). Each \throws
    /// InputError when a record or block on the way does not decode (only
    /// in a damaged or crafted stream; error() then says why).

    /// The state after the block that ends level k (the coarsest level is
    /// the base, kInputLevel the input). \throws InvalidArgument if no intact
    /// block ends it.
    std::uint64_t seek_level(std::uint16_t level);
    /// The state whose measured resolution is closest to `length`, at record
    /// granularity: block headers bracket it, then a binary search over the
    /// records between two block boundaries measures the real mesh.
    /// \pre length > 0 (the CLI checks it).
    std::uint64_t seek_resolution(double length);
    /// The first state with at least n vertices, or, when none has, the
    /// first with the most.
    std::uint64_t seek_vertices(std::size_t n);
    /// As seek_vertices, for faces.
    std::uint64_t seek_faces(std::size_t n);
    /// The coarsest state whose stored bound on the distance to the input is
    /// at most e: the first block in stream order whose bound is ≤ e (bounds
    /// are per block). \throws InvalidArgument when no block's bound is.
    std::uint64_t seek_max_error(double e);

private:
    bool index(std::string& why);
    void reset_to_base();
    /// Applies the records from position_ up to `until` (at least one) that
    /// lie in position_'s block.
    bool advance(std::uint64_t until);
    bool undo_one();
    template <class Count>
    std::uint64_t seek_count(std::size_t n, Count count);
    std::size_t block_of(std::uint64_t record) const;
    bool open_block(std::size_t b, std::uint64_t record);

    std::string bytes_, name_;
    ReplayerOptions options_;
    StreamInfo info_;
    std::vector<BlockInfo> blocks_;
    std::string error_;
    std::uint64_t available_ = 0, position_ = 0;
    std::size_t reserved_splits_ = 0; // vertex splits the mesh has room for (index())
    detail::ReplayMesh mesh_;
    std::vector<detail::UndoEntry> journal_; // undoes records [position_ − size, position_)
    // The block being decoded and the record its decoder is at.
    std::size_t open_ = std::size_t(-1);
    std::uint64_t decoder_at_ = 0;
    std::vector<std::string> sections_;
    detail::RecordDecoder decoder_;
};

} // namespace meshres::stream
