// Copyright meshres developers. MIT licence.
// OBJ / OFF / PLY writers. The mesh is validated first so that a bad mesh
// never replaces an existing file; output goes through OutputFiles.

#include "core/error.h"
#include "core/geometry/vertex_normals.h"
#include "core/io/atomic_file.h"
#include "core/io/draco_io.h"
#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <ostream>
#include <string>

namespace meshres {

namespace {

/// Appends to a string and hands it to the stream in large chunks:
/// far cheaper than formatted ostream output per number.
class ChunkWriter
{
public:
    explicit ChunkWriter(std::ostream& os) : os_(os) { buf_.reserve(chunk + 256); }
    ~ChunkWriter() = default;
    ChunkWriter(const ChunkWriter&) = delete;
    ChunkWriter& operator=(const ChunkWriter&) = delete;

    void text(std::string_view s)
    {
        buf_.append(s);
        maybe_flush();
    }
    void number(float v)
    {
        char tmp[32];
        // Shortest representation that reads back to the same float.
        const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
        buf_.append(tmp, r.ptr);
    }
    void number(std::uint64_t v)
    {
        char tmp[24];
        const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
        buf_.append(tmp, r.ptr);
    }
    void byte(std::uint8_t v) { buf_.push_back(static_cast<char>(v)); }
    void u32_le(std::uint32_t v)
    {
        const char b[4] = {static_cast<char>(v & 0xff), static_cast<char>((v >> 8) & 0xff),
                           static_cast<char>((v >> 16) & 0xff), static_cast<char>(v >> 24)};
        buf_.append(b, 4);
    }
    void f32_le(float v) { u32_le(std::bit_cast<std::uint32_t>(v)); }
    void maybe_flush()
    {
        if (buf_.size() >= chunk)
            flush();
    }
    void flush()
    {
        os_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
        buf_.clear();
    }

private:
    static constexpr std::size_t chunk = 1 << 20;
    std::ostream& os_;
    std::string buf_;
};

void validate(const IndexedMesh& mesh, std::uint64_t max_vertices, const char* format)
{
    const std::size_t n = mesh.positions.size();
    if (n > max_vertices)
        throw InvalidArgument("write_mesh: " + std::to_string(n) + " vertices is more than " + format +
                              " can index");
    for (std::size_t i = 0; i < n; ++i)
        if (!mesh.positions[i].allFinite())
            throw InvalidArgument("write_mesh: vertex " + std::to_string(i) + " has a non-finite position");
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
        for (const std::uint32_t v : mesh.triangles[f])
            if (v >= n)
                throw InvalidArgument("write_mesh: triangle " + std::to_string(f) + " references vertex " +
                                      std::to_string(v) + " but the mesh has " + std::to_string(n) + " vertices");
}

// Vertex lines "PREFIX x y z" then face lines "PREFIX a b c", indices from
// `base`: OBJ ("v ", "f ", 1) and the body of OFF and ASCII PLY ("", "3 ", 0).
struct AsciiLayout
{
    const char* vertex_prefix;
    const char* face_prefix;
    std::uint64_t index_base;
};
constexpr AsciiLayout kObjLayout{"v ", "f ", 1}, kCountedLayout{"", "3 ", 0};

void write_ascii_body(ChunkWriter& w, const IndexedMesh& mesh, const AsciiLayout& layout = kCountedLayout)
{
    for (const auto& p : mesh.positions) {
        w.text(layout.vertex_prefix);
        w.number(p.x());
        w.text(" ");
        w.number(p.y());
        w.text(" ");
        w.number(p.z());
        w.text("\n");
    }
    for (const Triangle& t : mesh.triangles) {
        w.text(layout.face_prefix);
        w.number(std::uint64_t{t[0]} + layout.index_base);
        w.text(" ");
        w.number(std::uint64_t{t[1]} + layout.index_base);
        w.text(" ");
        w.number(std::uint64_t{t[2]} + layout.index_base);
        w.text("\n");
    }
}

void write_obj(std::ostream& os, const IndexedMesh& mesh)
{
    ChunkWriter w(os);
    w.text("# meshres\n");
    write_ascii_body(w, mesh, kObjLayout);
    w.flush();
}

void write_off(std::ostream& os, const IndexedMesh& mesh)
{
    ChunkWriter w(os);
    w.text("OFF\n");
    w.number(std::uint64_t{mesh.positions.size()});
    w.text(" ");
    w.number(std::uint64_t{mesh.triangles.size()});
    w.text(" 0\n");
    write_ascii_body(w, mesh);
    w.flush();
}

void write_ply(std::ostream& os, const IndexedMesh& mesh, bool ascii)
{
    ChunkWriter w(os);
    w.text(ascii ? "ply\nformat ascii 1.0\n" : "ply\nformat binary_little_endian 1.0\n");
    w.text("comment meshres\nelement vertex ");
    w.number(std::uint64_t{mesh.positions.size()});
    w.text("\nproperty float x\nproperty float y\nproperty float z\nelement face ");
    w.number(std::uint64_t{mesh.triangles.size()});
    w.text("\nproperty list uchar int vertex_indices\nend_header\n");
    if (ascii) {
        write_ascii_body(w, mesh);
    } else {
        for (const auto& p : mesh.positions) {
            w.f32_le(p.x());
            w.f32_le(p.y());
            w.f32_le(p.z());
            w.maybe_flush();
        }
        for (const Triangle& t : mesh.triangles) {
            w.byte(3);
            w.u32_le(t[0]);
            w.u32_le(t[1]);
            w.u32_le(t[2]);
            w.maybe_flush();
        }
    }
    w.flush();
}

} // namespace

void write_mesh(const std::filesystem::path& path, const IndexedMesh& mesh, const WriteOptions& options)
{
    OutputFiles files;
    write_mesh(files, path, mesh, options);
    files.commit();
}

void write_mesh(OutputFiles& files, const std::filesystem::path& path, const IndexedMesh& mesh,
                const WriteOptions& options)
{
    const auto format = format_from_extension(path);
    if (!format || !is_writable(*format)) {
        const std::string ext = path.extension().string();
        throw InvalidArgument("write_mesh: cannot write " + path.string() + ": unsupported extension '" + ext +
                              "' (expected .obj, .off, .ply, .gltf, .glb or .drc)");
    }
    switch (*format) {
    case MeshFormat::obj:
        validate(mesh, std::numeric_limits<std::uint32_t>::max(), "OBJ");
        files.add(path, [&](std::ostream& os) { write_obj(os, mesh); });
        break;
    case MeshFormat::off:
        validate(mesh, std::numeric_limits<std::uint32_t>::max(), "OFF");
        files.add(path, [&](std::ostream& os) { write_off(os, mesh); });
        break;
    case MeshFormat::ply:
        // `property list uchar int`: indices are signed 32-bit.
        validate(mesh, std::uint64_t{std::numeric_limits<std::int32_t>::max()} + 1, "PLY");
        files.add(path, [&](std::ostream& os) { write_ply(os, mesh, options.ply_ascii); });
        break;
    case MeshFormat::gltf:
    case MeshFormat::glb: {
        GltfExportOptions o;
        o.normals = options.normals;
        o.draco = options.gltf_draco;
        o.quantize = options.gltf_quantize;
        o.draco_options = options.draco;
        GltfDocument doc;
        doc.meshes.push_back({&mesh, path.stem().string(), {}});
        write_gltf(files, path, doc, o);
        break;
    }
    case MeshFormat::drc: {
        validate(mesh, std::numeric_limits<std::int32_t>::max(), "Draco");
        const auto normals = options.normals ? area_weighted_normals(mesh) : std::vector<Eigen::Vector3f>{};
        files.add(path, encode_draco(mesh, normals, options.draco).bytes);
        break;
    }
    case MeshFormat::stl: break;
    }
}

} // namespace meshres
