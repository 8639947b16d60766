// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Progressive stream writer and incremental reader (format: stream/FORMAT.md).

#include "core/hierarchy/hierarchy.h"
#include "core/surface_mesh.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace meshres::stream {

struct WriteOptions
{
    std::uint32_t records_per_block = 4096; ///< a block also ends at every level boundary
    int zstd_level = 9;
    bool down_to_input = true; ///< false: stop at level 0 (the input is not reproduced)
};

/// Encodes a hierarchy: the coarsest level as the base, then refinement
/// records through every level back to the input. Deterministic.
/// \throws InvalidArgument if the hierarchy's log does not replay.
std::string encode(const Hierarchy& hierarchy, const WriteOptions& options = {});

/// encode(), written atomically. \throws OutputError.
void write(const std::filesystem::path& path, const Hierarchy& hierarchy, const WriteOptions& options = {});

/// What a block header says about the state after it.
struct BlockInfo
{
    std::uint64_t offset = 0, size = 0; ///< byte range of the block in the stream
    bool base = false, ends_level = false;
    std::uint16_t level = 0;            ///< kInputLevel for the input itself
    std::uint32_t records = 0, vertices = 0, faces = 0;
    float resolution = 0, error = 0;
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
    const SurfaceMesh& mesh() const { return mesh_; }
    const std::vector<BlockInfo>& blocks() const { return blocks_; } ///< applied blocks, in order
    const std::string& error() const { return error_; }
    bool header_read() const { return header_read_; }
    std::uint32_t level_count() const { return level_count_; }
    std::uint32_t block_count() const { return block_count_; }
    std::uint64_t record_count() const { return record_count_; }
    std::uint64_t records_applied() const { return records_applied_; }
    bool stopped() const { return stopped_ || !error_.empty(); } ///< target reached or error
    bool complete() const { return blocks_.size() == block_count_ && header_read_; }
    /// True when decoding stopped inside a block (a record that did not fit):
    /// the mesh is valid but is not a state the stream's writer produced.
    bool stopped_inside_block() const { return partial_block_; }

private:
    bool decode_block(const std::uint8_t* header, const std::uint8_t* payload);
    bool apply_records(const std::string& data, std::uint32_t count);

    std::string name_;
    std::uint16_t stop_level_;
    std::vector<std::uint8_t> buffer_;
    std::size_t consumed_ = 0;
    std::uint64_t offset_base_ = 0; // stream offset of buffer_[0]
    bool header_read_ = false, has_mesh_ = false, stopped_ = false, partial_block_ = false;
    std::uint32_t level_count_ = 0, block_count_ = 0;
    std::uint64_t record_count_ = 0, records_applied_ = 0;
    SurfaceMesh mesh_;
    std::vector<BlockInfo> blocks_;
    std::string error_;
};

/// Reads a whole stream (or the prefix present) from a file.
/// \throws InputError when the file cannot be read or holds no valid base.
Decoder read_file(const std::filesystem::path& path, std::uint16_t stop_at_level = 0xffff);

} // namespace meshres::stream
