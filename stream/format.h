// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Layout constants of the progressive stream, version 1. The normative
/// description is stream/FORMAT.md; this header and that file change together.

#include <cstdint>

namespace meshres::stream {

inline constexpr char kFileMagic[4] = {'M', 'R', 'E', 'S'};
inline constexpr char kBlockMagic[4] = {'B', 'L', 'K', '1'};
inline constexpr std::uint16_t kVersion = 1;
inline constexpr std::size_t kFileHeaderSize = 56;  ///< 48 bytes of fields + XXH64
inline constexpr std::size_t kBlockHeaderSize = 48; ///< 40 bytes of fields + XXH64
/// A reader refuses blocks that claim more than this once decompressed.
inline constexpr std::uint32_t kMaxBlockBytes = 256u << 20;
/// Level number of the blocks that lead from level 0 back to the input.
inline constexpr std::uint16_t kInputLevel = 0xffff;

enum class BlockKind : std::uint8_t
{
    base = 0,       ///< the coarsest level's mesh
    refinement = 1, ///< refinement records, coarse to fine
};

enum : std::uint8_t
{
    kBlockEndsLevel = 1, ///< the state after this block is a whole level
};

/// Refinement record types (one byte each, then the fields in FORMAT.md).
enum class RecordType : std::uint8_t
{
    vertex_split = 1, ///< undoes a collapse
    edge_collapse = 2, ///< undoes a split
    flip = 3,
    move = 4,
};

} // namespace meshres::stream
