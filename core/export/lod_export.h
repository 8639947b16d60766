// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Exporting levels of detail: one file per level (.glb, .gltf + .bin, .drc)
/// and one glTF bundle of all levels (MSFT_lod with MSFT_screencoverage
/// hints). Independent of where the levels come from (a stream, a hierarchy).

#include "core/indexed_mesh.h"
#include "core/io/draco_io.h"

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace meshres {

/// One level and the numbers that describe it.
struct ExportLevel
{
    unsigned level = 0; ///< 0 is the finest; files are named level_<level>.*
    IndexedMesh mesh;
    double resolution = 0; ///< median edge length
    double spread = 0;     ///< edge length spread (q3 - q1)
    double error = 0;      ///< bound on the distance to the input
};

/// How MSFT_screencoverage values are derived from resolutions.
struct ScreenCoverageOptions
{
    /// A level is good enough while its median edge projects to at most this
    /// many pixels...
    double edge_pixels = 4;
    /// ...on a viewport this many pixels tall.
    double viewport_pixels = 1080;
};

/// MSFT_screencoverage for `levels` (finest first): coverage is the fraction
/// of the viewport height spanned by the bounding-box diagonal `diagonal`.
/// An edge of length r then spans r / diagonal * coverage * viewport_pixels
/// pixels, so level k+1 suffices below coverage
/// edge_pixels * diagonal / (r_{k+1} * viewport_pixels); that is value k.
/// The last value is where even the coarsest level's whole diagonal spans
/// a single pixel (1 / viewport_pixels): below it the object is culled.
/// Values are clamped to [0, 1] and made non-increasing.
/// \throws InvalidArgument  no levels, non-positive diagonal or options, or a
///                          non-positive resolution.
std::vector<double> screen_coverage(std::span<const ExportLevel> levels, double diagonal,
                                    const ScreenCoverageOptions& options = {});

enum class LevelFormat { glb, gltf, drc };

struct LodExportOptions
{
    std::vector<LevelFormat> formats{LevelFormat::glb};
    bool bundle = true;    ///< also write lods.glb
    bool normals = true;   ///< area-weighted per-vertex normals in every file
    bool draco = false;    ///< glTF files: KHR_draco_mesh_compression
    bool quantize = false; ///< glTF files: KHR_mesh_quantization
    DracoOptions draco_options; ///< .drc files and Draco-compressed glTF
    ScreenCoverageOptions coverage;
};

struct ExportedFile
{
    std::filesystem::path path;
    int level = -1; ///< -1 for the bundle
    std::uint64_t bytes = 0;
};

/// Writes, into the existing directory `dir`, level_<k>.{glb,gltf+bin,drc}
/// for every level and format, then lods.glb holding every level (finest
/// first, in the order given) with MSFT_lod on node 0 and each level's level,
/// resolution, spread, vertices, faces and error in its mesh's extras. The
/// files replace their destinations together (OutputFiles): when one cannot
/// be written, none is replaced.
/// \throws InvalidArgument  no levels, levels not ordered finest first (strictly
///                          increasing `level`), empty meshes, or bad options.
/// \throws OutputError      a file cannot be written.
std::vector<ExportedFile> export_levels(const std::filesystem::path& dir, std::span<const ExportLevel> levels,
                                        const LodExportOptions& options = {});

} // namespace meshres
