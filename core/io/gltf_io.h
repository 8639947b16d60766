// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// glTF 2.0 (.gltf JSON with .bin or data: buffers, and binary .glb).
///
/// Reading goes through tinygltf (Debian libtinygltf-dev) for the JSON, after
/// our own checks of the GLB container and the JSON nesting depth; every
/// accessor, buffer view and index is then checked here against the bytes
/// actually present before anything is read or allocated.
///
/// Writing builds the JSON ourselves (nlohmann::json, keys in a fixed order)
/// because tinygltf's stream writer cannot write an external .bin, which we
/// must write atomically before the .gltf. Draco payloads come from Draco's
/// own encoder (core/io/draco_io.h). Output is deterministic: the asset's
/// generator is the fixed "meshres 0.1" and nothing depends on time.

#include "core/indexed_mesh.h"
#include "core/io/draco_io.h"
#include "core/io/mesh_io.h"

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace meshres {

/// Parses a glTF asset (`binary`: GLB) into one mesh: every triangle
/// primitive (modes TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN) of every mesh
/// instance reachable from the default scene (scene 0 when none is set;
/// all root nodes when there are no scenes), transformed to world space by
/// the composed node matrices / TRS, merged in node order. Faces of nodes
/// whose world matrix has a negative determinant are flipped, as glTF
/// requires. POSITION may be float or, per KHR_mesh_quantization, (un)signed
/// 8/16-bit, normalized or not; KHR_draco_mesh_compression primitives are
/// decoded with Draco. Materials, normals, textures, skins and morph targets
/// are ignored. External buffers are resolved against `base_dir`; when it is
/// empty only embedded (GLB or data:) buffers are allowed. External files are
/// subject to `options.max_file_bytes`, and the merged result may use at most
/// 64 times the input's bytes, external buffers included (at least 256 MiB),
/// so instancing cannot blow memory up. Points and lines primitives are
/// skipped (a mesh file may carry wireframes); the error for a file with no
/// triangles names the first one skipped.
/// \throws InputError naming `name` for anything unsupported or malformed:
///         a bad GLB header or chunk, invalid JSON or glTF, missing POSITION,
///         sparse accessors, accessors or buffer views out of bounds,
///         out-of-range indices, missing external files, a node graph that
///         is not a tree, non-finite transforms or coordinates, an unknown
///         primitive mode, or no triangles at all.
IndexedMesh read_gltf(std::string_view data, bool binary, const std::string& name,
                      const std::filesystem::path& base_dir, const ReadOptions& options = {});

/// How meshes are stored in an exported glTF.
struct GltfExportOptions
{
    bool binary = true;   ///< GLB; false: .gltf JSON plus a .bin beside it
    bool normals = true;  ///< write NORMAL (area-weighted, see vertex_normals.h)
    /// KHR_draco_mesh_compression (required by the file): each primitive is a
    /// Draco payload from Draco's encoder with `draco_options`.
    bool draco = false;
    /// KHR_mesh_quantization (required by the file): positions as int16 on a
    /// grid of max extent / 65534 (the node's translation and scale map them
    /// back), normals as normalized int16. With `draco` too, these integers
    /// are the Draco payload, coded losslessly (Draco's own position bits are
    /// then not used).
    bool quantize = false;
    DracoOptions draco_options;
};

/// One mesh to export, with numbers for its `extras`.
struct GltfMeshEntry
{
    const IndexedMesh* mesh = nullptr;
    std::string name;
    std::vector<std::pair<std::string, double>> extras; ///< written in this order
};

/// What to export. Without `lod`, every mesh gets a root node in the scene.
/// With `lod`, meshes are levels of detail, finest first: node 0 (the only
/// node in the scene) holds meshes[0] and the MSFT_lod extension listing the
/// nodes of the coarser levels, and `screen_coverage` (one value per level,
/// non-increasing, in [0, 1]) becomes its MSFT_screencoverage extras.
struct GltfDocument
{
    std::vector<GltfMeshEntry> meshes;
    bool lod = false;
    std::vector<double> screen_coverage;
};

/// The bytes of an export: `main` is the GLB, or the .gltf JSON whose buffer
/// refers to `bin_uri`, with `bin` the contents of that file.
struct GltfBytes
{
    std::string main;
    std::string bin;
};

/// Encodes `doc`. Deterministic: same input, same bytes.
/// \throws InvalidArgument  no meshes, a null or empty mesh, an index out of
///                          range, a non-finite position, more than 2^32 - 1
///                          bytes, or bad lod data.
/// \throws OutputError      Draco refused to encode.
GltfBytes encode_gltf(const GltfDocument& doc, const GltfExportOptions& options, const std::string& bin_uri = "");

/// Writes `doc` to `path` (.glb, or .gltf with the .bin beside it named after
/// it: level_0.gltf + level_0.bin). The two files replace their
/// destinations together (OutputFiles), the .bin first, so a .gltf never
/// refers to a missing or partial .bin. `options.binary` is ignored: the
/// extension decides.
/// \throws InvalidArgument as encode_gltf, or an extension other than .glb/.gltf.
/// \throws OutputError     a file cannot be written.
void write_gltf(const std::filesystem::path& path, const GltfDocument& doc, GltfExportOptions options);

/// write_gltf() into `files`: the file or files appear at files.commit().
/// \returns the bytes of each file added (the .bin first).
std::vector<std::uint64_t> write_gltf(OutputFiles& files, const std::filesystem::path& path, const GltfDocument& doc,
                                      GltfExportOptions options);

/// The grid step of `quantize` for `mesh`: max extent of its bounding box /
/// 65534 (0 for a single point). Every coordinate read back is within half a
/// step of the original (plus float rounding of the node transform).
double gltf_quantization_step(const IndexedMesh& mesh);

} // namespace meshres
