// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The container layer of the stream (stream/FORMAT.md): the file header,
/// block headers with their checksums, and the zstd-compressed sections of a
/// block payload. Parsing checks every count against the bytes that hold it
/// before anything is allocated.

#include "stream/format.h"
#include "stream/quantization.h"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace meshres::stream::detail {

struct FileHeader
{
    std::uint16_t version = kVersion, flags = 0;
    std::uint32_t levels = 0, blocks = 0;
    std::uint64_t records = 0;
    float bbox_min[3] = {0, 0, 0}, bbox_max[3] = {0, 0, 0};
    std::uint8_t quantization_bits = 0; ///< 0 = lossless float32
    std::uint8_t cell_bits = 0;         ///< StreamInfo::cell_bits; 0 in a lossless stream

    bool quantized() const { return (flags & kFlagQuantized) != 0; }
    bool split_modes() const { return (flags & kFlagSplitModes) != 0; }
    bool kept_by_equation4() const { return (flags & kFlagKeptByEquation4) != 0; }
    bool right_wing_by_opposition() const { return (flags & kFlagRightWingOpposite) != 0; }
    Quantization quantization() const;
};

/// The stream's checksum (FORMAT.md): the low 32 bits of XXH64, seed 0, of
/// the `a_size` bytes at `a` followed by the `b_size` bytes at `b`.
std::uint32_t checksum32(const void* a, std::size_t a_size, const void* b = nullptr, std::size_t b_size = 0);

/// The checksum a file header stores in its last 4 bytes: of the
/// kFileHeaderSize − 4 bytes before them, at `header`.
std::uint32_t file_header_checksum(const std::uint8_t* header);

/// The kFileHeaderSize header bytes, checksum included.
/// \throws InvalidArgument when h.records does not fit in 32 bits.
std::string serialize(const FileHeader& h);
/// Parses and verifies kFileHeaderSize bytes; false with `why` when they are
/// not a stream this reader can decode.
bool parse_file_header(const std::uint8_t* bytes, FileHeader& out, std::string& why);

struct BlockHeader
{
    BlockKind kind = BlockKind::refinement;
    std::uint8_t flags = 0;
    std::uint16_t level = 0;
    std::uint32_t stored_size = 0, raw_size = 0;
    std::uint32_t items = 0, items2 = 0;
    std::uint32_t vertices = 0, faces = 0;
    float resolution = 0, error = 0;
    std::uint32_t header_size = 0; ///< set by parse_block_header(): the payload starts there

    bool operator==(const BlockHeader&) const = default;
};

/// Header bytes (checksum over the header and `payload`) followed by
/// `payload`. A base block's items and items2 are its vertex and face
/// counts, which are the state's after it: they are stored once.
std::string serialize_block(const BlockHeader& h, const std::string& payload);

enum class HeaderStatus
{
    ok,
    incomplete, ///< the bytes end inside the header: more may come
    invalid,    ///< not a block header (`why` says what)
};
/// Parses the block header at `bytes`, of which `available` are present
/// (at most kMaxBlockHeaderSize are read), without verifying the checksum:
/// the payload may not have arrived yet.
HeaderStatus parse_block_header(const std::uint8_t* bytes, std::size_t available, BlockHeader& out, std::string& why);
/// The checksum the block at `block`, parsed into `h`, should store in the
/// last 4 bytes of its header: of the header bytes before them and of its
/// payload (h.stored_size bytes after h.header_size).
std::uint32_t block_checksum(const std::uint8_t* block, const BlockHeader& h);
/// Whether the block at `block`, parsed into `h`, stores block_checksum().
bool block_checksum_ok(const std::uint8_t* block, const BlockHeader& h);

/// A block of a stream in memory.
struct BlockView
{
    BlockHeader header;
    const std::uint8_t* at = nullptr; ///< its first header byte
    std::size_t offset = 0;           ///< of `at` in the stream
    const std::uint8_t* payload() const { return at + header.header_size; }
};
/// The blocks of `bytes` (a stream or a prefix), in order, up to the first
/// that does not parse or is not all there; checksums are not verified. For
/// tools and tests: readers go through Decoder and Replayer.
std::vector<BlockView> block_views(std::string_view bytes);

/// The section count of a block of `kind`.
inline unsigned section_count(BlockKind kind)
{
    return kind == BlockKind::base ? unsigned(kBaseSections) : unsigned(kRefinementSections);
}

/// Compresses each section of a block of `kind` into its own zstd frame
/// (each has its own entropy tables, which is what makes the split pay):
/// u8 count, the dictionary mask, count × (varint stored size, varint raw
/// size), then the sections. A frame has no magic number and no content
/// size; it uses the section's dictionary (section_dictionaries.h) when that
/// makes it smaller; a section that zstd does not shrink is stored as it is
/// (stored size = raw size); empty sections store nothing. `raw_total`
/// receives the sum of the raw sizes.
/// \pre sections.size() == section_count(kind)
/// \throws InvalidArgument when a section is too large for the format.
std::string pack_sections(BlockKind kind, const std::vector<std::string>& sections, int zstd_level,
                          std::uint32_t& raw_total);

/// The section table at the start of a block's payload.
struct SectionTable
{
    unsigned count = 0;
    std::uint32_t table_bytes = 0; ///< count byte, mask and varints
    std::uint32_t stored[kMaxSections] = {}, raw[kMaxSections] = {};
    bool dictionary[kMaxSections] = {}; ///< the frame uses the section's dictionary
};
/// Reads and checks the table of a payload of `size` bytes of a block of
/// `kind` whose raw sizes must add up to `declared_raw`; false with `why` if
/// it is malformed.
bool read_section_table(const std::uint8_t* payload, std::uint32_t size, std::uint32_t declared_raw, BlockKind kind,
                        SectionTable& table, std::string& why);

/// Inverse of pack_sections into `out` (buffers are reused). Checks the
/// count, every declared size against the bytes present, kMaxBlockBytes and
/// kMaxExpansion before allocating, and that each frame fills its section exactly.
bool unpack_sections(const std::uint8_t* payload, std::uint32_t size, std::uint32_t declared_raw, BlockKind kind,
                     std::vector<std::string>& out, std::string& why);

} // namespace meshres::stream::detail
