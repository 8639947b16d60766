// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Draco meshes (.drc, and the payload of glTF's KHR_draco_mesh_compression),
/// encoded and decoded by Google's Draco library (Debian libdraco-dev). We
/// never hand-write the codec; this file only maps between `IndexedMesh` and
/// `draco::Mesh` and checks what the decoder returns.

#include "core/indexed_mesh.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace meshres {

/// Encoder settings, as draco_encoder's -qp / -qn / -cl.
struct DracoOptions
{
    /// Position quantization bits, 1..30 (Draco quantizes each coordinate on a
    /// grid of 2^bits - 1 steps over the largest extent of the bounding box).
    int position_bits = 14;
    /// Normal quantization bits (octahedral), 1..30.
    int normal_bits = 10;
    /// 0 (fastest) .. 10 (smallest); Draco's speed options are 10 - level.
    int compression_level = 7;
};

/// What `encode_draco` produced.
struct DracoEncoded
{
    std::string bytes;
    int position_id = -1; ///< unique id of the POSITION attribute
    int normal_id = -1;   ///< unique id of the NORMAL attribute, -1 without normals
};

/// Encodes a triangle mesh, with per-vertex normals when `normals` is not
/// empty. Deterministic.
/// \throws InvalidArgument  no triangles, an index out of range, a non-finite
///                          position, `normals` neither empty nor one per
///                          vertex, or options out of range.
/// \throws OutputError      Draco refused to encode (its message is included).
DracoEncoded encode_draco(const IndexedMesh& mesh, std::span<const Eigen::Vector3f> normals,
                          const DracoOptions& options = {});

/// Lossless Draco encoding of integer positions and normals, for
/// KHR_mesh_quantization data inside KHR_draco_mesh_compression: Draco's own
/// quantization is not applied (the values already are on a grid), only its
/// prediction and entropy coding at `compression_level`. POSITION is a
/// POSITION attribute, normals (optional) a GENERIC one; both int16, 3 components.
/// \throws InvalidArgument  no triangles, an index out of range, `normals`
///                          neither empty nor one per position, a bad level.
/// \throws OutputError      Draco refused to encode.
DracoEncoded encode_draco_int16(std::span<const std::array<std::int16_t, 3>> positions,
                                std::span<const std::array<std::int16_t, 3>> normals,
                                std::span<const Triangle> triangles, int compression_level);

/// The largest distance between grid points Draco quantizes positions to,
/// for `bits` over the bounding box of `mesh`: max extent / (2^bits - 1).
/// Every decoded coordinate is within half of it of the original.
/// \throws InvalidArgument for bits outside 1..30.
double draco_quantization_step(const IndexedMesh& mesh, int bits);

/// A decoded Draco mesh. `normals` is empty when none was read (decode_draco).
struct DracoDecoded
{
    IndexedMesh mesh;
    std::vector<Eigen::Vector3f> normals;
};

/// Decodes a Draco mesh. `position_unique_id` selects the position attribute
/// by unique id (as KHR_draco_mesh_compression does); -1 takes the first
/// POSITION attribute. `normal_unique_id` likewise selects the normals; -1
/// takes the first NORMAL attribute, but only when the positions are the
/// first too (a glTF primitive names both, so one that names no normals
/// gets none). `name` appears in error messages.
/// The result has at least one triangle, every index in range, and finite
/// positions and normals.
/// \throws InputError  not a Draco mesh (garbage, a point cloud, truncated,
///                     an unsupported version), no such position attribute,
///                     fewer than 3 components, indices out of range,
///                     non-finite values or no triangles.
DracoDecoded decode_draco(std::string_view bytes, const std::string& name, int position_unique_id = -1,
                          int normal_unique_id = -1);

} // namespace meshres
