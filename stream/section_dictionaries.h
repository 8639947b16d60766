// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The format's zstd dictionaries (stream/FORMAT.md, "Section dictionaries").
///
/// A small section pays for its own entropy tables in its zstd frame: on the
/// shared meshes' 14-bit levels, 5-20% of a section's bytes. Each section of
/// each block kind has one dictionary, fixed by the format version: entropy
/// tables trained by tools/dictionaries/train_dictionaries.cpp on streams of
/// generated meshes (never on the meshes the benchmarks report), with a few
/// bytes of content. A frame may use it or not (a bit in the section table).

#include "stream/format.h"

#include <cstdint>
#include <span>

namespace meshres::stream::detail {

/// The dictionary of `section` in blocks of `kind`; empty when the format has
/// none for it (then no frame of that section may use one).
std::span<const std::uint8_t> section_dictionary(BlockKind kind, unsigned section);

} // namespace meshres::stream::detail
