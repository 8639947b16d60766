// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Reading and writing triangle meshes (OBJ, OFF, PLY, STL, glTF/GLB, Draco)
/// as `IndexedMesh`.
///
/// The readers are hardened against malformed input: every problem is
/// reported as `InputError` naming the file and, for text formats, the line.
/// Header counts are never trusted for allocation before they are checked
/// against the number of bytes actually present. Coordinates are in the file's
/// own units; nothing is rescaled.

#include "core/indexed_mesh.h"
#include "core/io/atomic_file.h"
#include "core/io/draco_io.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace meshres {

/// The file formats understood by `read_mesh` / `write_mesh`.
enum class MeshFormat { obj, off, ply, stl, gltf, glb, drc };

/// The format implied by the file extension (case-insensitive: `.obj`,
/// `.off`, `.ply`, `.stl`, `.gltf`, `.glb`, `.drc`), or nullopt for anything
/// else. Never throws.
std::optional<MeshFormat> format_from_extension(const std::filesystem::path& path);

/// True for the formats `write_mesh` can write (all but STL). Never throws.
bool is_writable(MeshFormat format);

struct ReadOptions
{
    /// Merge vertices with exactly equal positions (see `weld_exact`).
    /// STL is always welded: it has no shared vertices at all.
    bool weld = false;
    /// Files larger than this are refused before anything is read, so a
    /// mistaken path cannot exhaust memory. The file is held in memory whole.
    std::uint64_t max_file_bytes = std::uint64_t{4} << 30;
};

/// Reads a mesh, choosing the parser by extension (see `format_from_extension`).
/// Polygons are fan-triangulated; per-vertex extras (normals, colours, texture
/// coordinates) are ignored. glTF/GLB: see `read_gltf` (external buffers are
/// resolved next to `path`); .drc: decoded by Draco (see `decode_draco`). The result has at least one triangle and every
/// index is < n_vertices(); it may still be non-manifold (see `repair`).
/// \throws InputError  missing/unreadable file, a directory, unknown extension,
///                     empty, truncated or malformed content, indices out of
///                     range, non-finite or out-of-float-range coordinates,
///                     or no triangles. The message names `path` and, for text
///                     formats, the line.
IndexedMesh read_mesh(const std::filesystem::path& path, const ReadOptions& options = {});

/// Parses a mesh already in memory. `name` is used only in error messages.
/// A .gltf given this way may only use embedded (data:) buffers.
/// \throws InputError  as `read_mesh`, except for file-system errors.
IndexedMesh read_mesh_from_memory(std::string_view data, MeshFormat format, const std::string& name,
                                  const ReadOptions& options = {});

struct WriteOptions
{
    /// PLY only: write `format ascii` instead of `binary_little_endian`.
    bool ply_ascii = false;
    /// glTF/GLB and .drc: add area-weighted per-vertex normals.
    bool normals = true;
    /// glTF/GLB: KHR_draco_mesh_compression (see GltfExportOptions).
    bool gltf_draco = false;
    /// glTF/GLB: KHR_mesh_quantization, int16 positions and normals (see GltfExportOptions).
    bool gltf_quantize = false;
    /// .drc and Draco-compressed glTF: quantization and compression level.
    DracoOptions draco;
};

/// Writes `mesh` in the format given by the extension of `path`: OBJ, OFF
/// (text, floats in shortest round-trip form, so reading back is bit-exact),
/// PLY (binary little endian, float32 x/y/z, uchar count + int indices),
/// GLB or .gltf + .bin (one mesh, see `write_gltf`) or Draco .drc (lossy:
/// positions quantized to `options.draco.position_bits`).
/// The write is atomic (see `OutputFiles`): on failure an existing file at
/// `path` (and a .gltf's .bin) is left untouched and no temporary file remains.
/// \throws InvalidArgument  unknown extension (named in the message), an index
///                          >= n_vertices(), a non-finite position, no
///                          triangles (glTF, Draco), bad Draco options, or
///                          more vertices than the format can index; checked
///                          before any file is created.
/// \throws OutputError      the file cannot be created or written (the message
///                          names the path and the system's reason).
void write_mesh(const std::filesystem::path& path, const IndexedMesh& mesh, const WriteOptions& options = {});

/// write_mesh() into `files` (OutputFiles, core/io/atomic_file.h): the file,
/// or a .gltf and its .bin, replace their destinations at files.commit(),
/// together with the set's other files.
/// \throws as write_mesh().
void write_mesh(OutputFiles& files, const std::filesystem::path& path, const IndexedMesh& mesh,
                const WriteOptions& options = {});

/// Merges vertices whose positions are exactly equal (bitwise, except that
/// -0 and +0 are equal) and rewrites the triangles. Deterministic: surviving
/// vertices keep the order of their first occurrence and that occurrence's
/// position, so a mesh without duplicates is unchanged. Faces that become
/// degenerate are kept (`repair` removes them). O(n) expected time.
/// Precondition: every index < n_vertices(). Never throws except std::bad_alloc.
void weld_exact(IndexedMesh& mesh);

} // namespace meshres
