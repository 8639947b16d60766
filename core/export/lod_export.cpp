// Copyright meshres developers. MIT licence.
#include "core/export/lod_export.h"

#include "core/error.h"
#include "core/geometry/vertex_normals.h"
#include "core/io/atomic_file.h"
#include "core/io/gltf_io.h"
#include "core/metrics/hausdorff.h"

#include <algorithm>
#include <cmath>

namespace meshres {

std::vector<double> screen_coverage(std::span<const ExportLevel> levels, double diagonal,
                                    const ScreenCoverageOptions& options)
{
    if (levels.empty())
        throw InvalidArgument("screen_coverage: no levels");
    if (!(diagonal > 0) || !(options.edge_pixels > 0) || !(options.viewport_pixels > 0))
        throw InvalidArgument("screen_coverage: the diagonal and options must be positive");
    std::vector<double> out(levels.size());
    for (std::size_t k = 0; k < levels.size(); ++k) {
        double c = 0;
        if (k + 1 < levels.size()) {
            const double r = levels[k + 1].resolution;
            if (!(r > 0))
                throw InvalidArgument("screen_coverage: level " + std::to_string(levels[k + 1].level) +
                                      " has no positive resolution");
            c = options.edge_pixels * diagonal / (r * options.viewport_pixels);
        } else {
            c = 1.0 / options.viewport_pixels;
        }
        c = std::clamp(c, 0.0, 1.0);
        if (k > 0)
            c = std::min(c, out[k - 1]);
        out[k] = c;
    }
    return out;
}

namespace {

const char* extension(LevelFormat f)
{
    switch (f) {
    case LevelFormat::glb: return ".glb";
    case LevelFormat::gltf: return ".gltf";
    case LevelFormat::drc: return ".drc";
    }
    return "";
}

std::vector<std::pair<std::string, double>> level_extras(const ExportLevel& l)
{
    return {{"level", double(l.level)},         {"resolution", l.resolution},
            {"spread", l.spread},               {"vertices", double(l.mesh.n_vertices())},
            {"faces", double(l.mesh.n_faces())}, {"error", l.error}};
}

} // namespace

std::vector<ExportedFile> export_levels(const std::filesystem::path& dir, std::span<const ExportLevel> levels,
                                        const LodExportOptions& options)
{
    if (levels.empty())
        throw InvalidArgument("export_levels: no levels");
    for (std::size_t i = 0; i < levels.size(); ++i) {
        if (levels[i].mesh.triangles.empty())
            throw InvalidArgument("export_levels: level " + std::to_string(levels[i].level) + " has no triangles");
        if (i > 0 && levels[i].level <= levels[i - 1].level)
            throw InvalidArgument("export_levels: levels must be given finest first (increasing level numbers)");
    }

    GltfExportOptions g;
    g.normals = options.normals;
    g.draco = options.draco;
    g.quantize = options.quantize;
    g.draco_options = options.draco_options;

    // Every file is written before any replaces its destination.
    OutputFiles files;
    std::vector<ExportedFile> out;
    for (const ExportLevel& l : levels) {
        const std::string stem = "level_" + std::to_string(l.level);
        for (const LevelFormat f : options.formats) {
            const std::filesystem::path p = dir / (stem + extension(f));
            if (f == LevelFormat::drc) {
                const auto normals =
                    options.normals ? area_weighted_normals(l.mesh) : std::vector<Eigen::Vector3f>{};
                out.push_back({p, int(l.level), files.add(p, encode_draco(l.mesh, normals, options.draco_options).bytes)});
            } else {
                GltfDocument doc;
                doc.meshes.push_back({&l.mesh, stem, level_extras(l)});
                const std::vector<std::uint64_t> bytes = write_gltf(files, p, doc, g);
                if (f == LevelFormat::gltf) {
                    std::filesystem::path bin = p;
                    bin.replace_extension(".bin");
                    out.push_back({bin, int(l.level), bytes.front()});
                }
                out.push_back({p, int(l.level), bytes.back()});
            }
        }
    }
    if (options.bundle) {
        GltfDocument doc;
        doc.lod = true;
        for (const ExportLevel& l : levels)
            doc.meshes.push_back({&l.mesh, "level_" + std::to_string(l.level), level_extras(l)});
        doc.screen_coverage = screen_coverage(levels, bbox_diagonal(levels.front().mesh), options.coverage);
        const std::filesystem::path p = dir / "lods.glb";
        out.push_back({p, -1, write_gltf(files, p, doc, g).back()});
    }
    files.commit();
    return out;
}

} // namespace meshres
