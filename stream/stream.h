// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Progressive stream writer and incremental reader (format: stream/FORMAT.md).
/// For random access in both directions see stream/replayer.h.

#include "core/hierarchy/hierarchy.h"
#include "core/surface_mesh.h"
#include "stream/quantization.h"
#include "stream/replay_mesh.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace meshres::stream {

namespace detail {
struct BlockHeader;
}

/// How a quantized stream predicts the kept vertex of a vertex split that
/// undoes an equation-4 collapse (file header flag bit 2). Measured on the
/// shared meshes at 14 bits (README): `equation4` makes the levels 11-20%
/// smaller than `mirror`, and replay about a third slower.
enum class KeptPrediction : std::uint8_t
{
    /// The endpoint for which equation 4 puts the collapsed vertex where it
    /// is, found by fixed-point steps (stream/FORMAT.md).
    equation4,
    /// The mirror image of the new vertex, shifted along the fan's normal:
    /// the fastest replay.
    mirror,
};

struct WriteOptions
{
    /// Records per block, at least 1 (the reader's granularity for prefixes
    /// and seeks); a block also ends at every level boundary.
    std::uint32_t records_per_block = 4096;
    int zstd_level = 19; ///< of every section's frame, 1..22 (the bytes depend on it, the reader does not)
    bool down_to_input = true; ///< false: stop at level 0 (the input is not reproduced)
    /// 0: lossless float32 positions. 8..30: positions on a grid of 2^bits
    /// points (2^bits − 1 steps) over the bounding box's largest extent; the
    /// reader then produces grid positions.
    int quantize_bits = 0;
    /// 0: records in waves over the whole mesh (the smallest stream). N > 0:
    /// tile by tile, about N vertices each, for faster replay of large meshes
    /// at some bytes (stream/schedule.h; 4-7% at 14 bits above 32,768
    /// vertices, where cells keep a tile's ranks consecutive). The format
    /// is the same either way.
    std::size_t tile_vertices = 0;
    /// Quantized streams: how a vertex split that undoes an equation-4
    /// collapse predicts its kept vertex (KeptPrediction).
    KeptPrediction kept_prediction = KeptPrediction::equation4;
    /// How a vertex split that undoes an equation-4 collapse names its right
    /// wing: true, by its distance from the point opposite the left wing
    /// (header flag bit 3; 0.1-0.9% smaller 14-bit levels on the shared
    /// meshes, 2.5% on the cylinder and a 1M-triangle sphere, for about 7%
    /// of the replay speed), unless the stream has split modes (hierarchies
    /// of mostly half-edge collapses, where it measured up to 0.26% larger);
    /// false, by its offset in the ring (README).
    bool right_wing_by_opposition = true;
    /// Quantized streams: records name vertices by their rank in cells of
    /// 2^cell_bits grid steps per axis (stream/vertex_cells.h), 0..5 (0: by
    /// vertex number); −1: chosen by the size of the largest state (0 up to
    /// 32,768 vertices). Lossless streams always use vertex numbers.
    int cell_bits = -1;
};

/// Encodes a hierarchy: the coarsest level as the base, then refinement
/// records through every level back to the input. Deterministic.
/// \throws InvalidArgument if the hierarchy has no level or its log does not
///         replay, on quantize_bits outside {0} ∪ [8, 30], cell_bits outside
///         [−1, 5], records_per_block of 0 or zstd_level outside [1, 22], or
///         when the stream would exceed the format's limits (2^32 − 1
///         records, a block of 256 MiB).
std::string encode(const Hierarchy& hierarchy, const WriteOptions& options = {});

/// encode(), written atomically. \throws InvalidArgument, OutputError.
void write(const std::filesystem::path& path, const Hierarchy& hierarchy, const WriteOptions& options = {});

/// What a block header says about the state after it.
struct BlockInfo
{
    std::uint64_t offset = 0, size = 0; ///< byte range of the block in the stream
    bool base = false, ends_level = false;
    std::uint16_t level = 0;            ///< kInputLevel for the input itself
    std::uint32_t records = 0, vertices = 0, faces = 0;
    std::uint64_t first_record = 0;     ///< records of the stream before this block
    /// The median edge length after the block: measured on every edge at a
    /// level's end (ends_level), else the median of a sample of at most
    /// 8,192 edges.
    float resolution = 0;
    /// A bound on the distance to the input after the block: the level's
    /// (inside a span, the coarser level's), plus the grid's rounding in a
    /// quantized stream.
    float error = 0;
};

/// What the file header says.
struct StreamInfo
{
    std::uint32_t levels = 0, blocks = 0;
    std::uint64_t records = 0;
    Eigen::Vector3f bbox_min = Eigen::Vector3f::Zero(), bbox_max = Eigen::Vector3f::Zero();
    Quantization quantization; ///< bits == 0: lossless
    /// Every vertex split says whether its kept vertex stays, is mirrored
    /// or shifted (a hierarchy of mostly half-edge collapses,
    /// CollapsePlacement::endpoint); else every one is mirrored.
    bool split_modes = false;
    /// Quantized: kept vertices are predicted by inverting equation 4
    /// (KeptPrediction::equation4), else by the mirror image.
    bool kept_by_equation4 = false;
    /// Mirrored splits rank their right wing by distance from the point
    /// opposite the left one (WriteOptions::right_wing_by_opposition).
    bool right_wing_by_opposition = false;
    /// Records name their first vertex by rank in cells of 2^cell_bits grid
    /// steps per axis (stream/vertex_cells.h); 0: by vertex number.
    unsigned cell_bits = 0;
};

/// Incremental reader: accepts bytes as they arrive and applies every block
/// that is complete and intact. Corruption or a bad record stops decoding at
/// the last good state (error() says why); missing bytes just wait.
class Decoder
{
public:
    /// `stop_at_level`: stop after the state of that level (kInputLevel: decode all).
    explicit Decoder(std::uint16_t stop_at_level = 0xffff, std::string name = "stream");

    /// Appends bytes and decodes; returns the number of blocks applied by this call.
    std::size_t feed(const void* data, std::size_t size);
    /// No more bytes will come: an unfinished stream becomes an error saying
    /// how much it holds (the state after the last whole block stands).
    void finish();

    bool has_mesh() const { return has_mesh_; }
    const SurfaceMesh& mesh() const { return mesh_.mesh(); }
    const std::vector<BlockInfo>& blocks() const { return blocks_; } ///< applied blocks, in order
    const std::string& error() const { return error_; }
    bool header_read() const { return header_read_; }
    const StreamInfo& info() const { return info_; }
    std::uint32_t level_count() const { return info_.levels; }
    std::uint32_t block_count() const { return info_.blocks; }
    std::uint64_t record_count() const { return info_.records; }
    /// Records applied to mesh(), also those of a block that then ended in an error.
    std::uint64_t records_applied() const { return records_applied_; }
    bool stopped() const { return stopped_ || !error_.empty(); } ///< target reached or error
    bool complete() const { return header_read_ && blocks_.size() == info_.blocks; }
    /// True when decoding stopped inside a block (a record that did not fit):
    /// the mesh is valid but is not a state the stream's writer produced.
    bool stopped_inside_block() const { return partial_block_; }

private:
    bool decode_block(const std::uint8_t* block, const detail::BlockHeader& header);

    std::string name_;
    std::uint16_t stop_level_;
    std::vector<std::uint8_t> buffer_;
    std::size_t consumed_ = 0;
    std::uint64_t offset_base_ = 0; // stream offset of buffer_[0]
    bool header_read_ = false, has_mesh_ = false, stopped_ = false, partial_block_ = false;
    StreamInfo info_;
    std::uint64_t records_applied_ = 0;
    detail::ReplayMesh mesh_;
    std::vector<std::string> sections_;
    std::vector<BlockInfo> blocks_;
    std::string error_;
};

/// Reads a whole stream (or the prefix present) from a file.
/// \throws InputError when the file cannot be read or holds no valid base.
Decoder read_file(const std::filesystem::path& path, std::uint16_t stop_at_level = 0xffff);

} // namespace meshres::stream
