// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Layout constants of the progressive stream (version kVersion). The normative
/// description is stream/FORMAT.md; this header and that file change together.

#include <cstddef>
#include <cstdint>

namespace meshres::stream {

inline constexpr char kFileMagic[4] = {'M', 'R', 'E', 'S'};
inline constexpr std::uint16_t kVersion = 13;
inline constexpr std::size_t kFileHeaderSize = 50; ///< 46 bytes of fields + a 32-bit checksum
/// A block header's first byte: this, with bit 1 = the kind, bit 0 = kBlockEndsLevel.
inline constexpr std::uint8_t kBlockTag = 0xb0;
/// The longest block header: the tag, six varints of at most 3 or 5 bytes,
/// two f32 and the checksum (most are 20-30 bytes).
inline constexpr std::size_t kMaxBlockHeaderSize = 1 + 3 + 5 * 5 + 8 + 4;
/// A reader refuses blocks that claim more than this once decompressed.
inline constexpr std::uint32_t kMaxBlockBytes = 256u << 20;
/// ... or more than this many times their stored size (zstd cannot expand
/// further), so that what a reader allocates is bounded by the file's size.
inline constexpr std::uint32_t kMaxExpansion = 1u << 15;
/// No block kind has more sections than this.
inline constexpr unsigned kMaxSections = 16;
/// Level number of the blocks that lead from level 0 back to the input.
inline constexpr std::uint16_t kInputLevel = 0xffff;

/// File header flags.
enum : std::uint16_t
{
    kFlagQuantized = 1, ///< positions on a grid of 2^bits points over the bounding box
    kFlagSplitModes = 2, ///< every vertex split carries a KeptVertex mode (hierarchies of half-edge collapses)
    kFlagKeptByEquation4 = 4, ///< quantized: a mirrored split's kept vertex is predicted by inverting equation 4
    kFlagRightWingOpposite = 8, ///< a mirrored split's right wing is ranked by distance from the left one's opposite
};
inline constexpr int kMinQuantizationBits = 8;
inline constexpr int kMaxQuantizationBits = 30;

enum class BlockKind : std::uint8_t
{
    base = 0,       ///< the coarsest level's mesh
    refinement = 1, ///< refinement records, coarse to fine
};

enum : std::uint8_t
{
    kBlockEndsLevel = 1, ///< the state after this block is a whole level
};

/// Refinement record types (the `types` section holds one byte per record:
/// the type, with kRunStart set when the record starts a run).
enum class RecordType : std::uint8_t
{
    vertex_split = 1,  ///< undoes a collapse
    edge_collapse = 2, ///< undoes a split
    flip = 3,
    move = 4,
};

/// Top bit of a type byte: the record's first vertex is absolute, not a gap
/// from the previous record's.
inline constexpr std::uint8_t kRunStart = 0x80;

/// Sections of a refinement block's payload, in stored order.
enum RefinementSection : unsigned
{
    kSecTypes,      ///< u8 per record
    kSecCenters,    ///< bucket per record: the rank of the record's first vertex, or its gap from the previous one
    kSecWingLeft,   ///< varint per vertex split
    kSecWingRight,  ///< varint per vertex split
    kSecRingOther,  ///< varint per collapse and flip
    kSecNewPos,     ///< 3 buckets per vertex split: the new vertex
    kSecKeptPos,    ///< mode bytes and 3 buckets per vertex split: the kept vertex
    kSecMovePos,    ///< 3 buckets per move
    kSecAlongNormal, ///< quantized streams: the last bucket of every position, the coordinate along its fan's normal
    kSecRawBits,    ///< the low bits of every bucket-coded value, in record order
    kRefinementSections
};

/// The section of the k-th (0, 1, 2) stored bucket of a position whose own
/// section is `own`: the third goes to kSecAlongNormal in a quantized stream,
/// except the kept vertex's when it is predicted by inverting equation 4
/// (header flag bit 2), which leaves small residuals on every axis.
inline unsigned position_bucket_section(unsigned own, int k, bool quantized, bool kept_by_equation4)
{
    return k == 2 && quantized && !(own == kSecKeptPos && kept_by_equation4) ? unsigned(kSecAlongNormal) : own;
}

/// Sections of the base block's payload, in stored order.
enum BaseSection : unsigned
{
    kSecGates,      ///< packed bits: does a new face lie across this edge?
    kSecRefs,       ///< varint per face corner that is not implied
    kSecBasePos,    ///< 3 buckets per vertex
    kSecBaseRaw,    ///< low bits of the buckets
    kBaseSections
};

} // namespace meshres::stream
