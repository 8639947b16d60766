// Copyright meshres developers. MIT licence.
// glTF / GLB writer. The JSON is built with nlohmann::ordered_json so keys
// come out in a fixed order; numbers are written in shortest round-trip form.

#include "core/error.h"
#include "core/geometry/vertex_normals.h"
#include "core/io/atomic_file.h"
#include "core/io/draco_io.h"
#include "core/io/gltf_io.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

namespace meshres {

namespace {

using json = nlohmann::ordered_json;

constexpr int kShort = 5122, kUnsignedShort = 5123, kUnsignedInt = 5125, kFloat = 5126;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

/// The binary buffer, every view starting on a 4-byte boundary.
class BinBuilder
{
public:
    /// Appends `size` bytes and returns the bufferView index describing them.
    int add(json& views, const void* data, std::size_t size, int target, std::size_t stride = 0)
    {
        const std::size_t offset = bytes_.size();
        bytes_.append(static_cast<const char*>(data), size);
        bytes_.resize((bytes_.size() + 3) / 4 * 4, '\0');
        json v;
        v["buffer"] = 0;
        v["byteOffset"] = offset;
        v["byteLength"] = size;
        if (stride)
            v["byteStride"] = stride;
        if (target)
            v["target"] = target;
        views.push_back(std::move(v));
        return int(views.size()) - 1;
    }
    const std::string& bytes() const { return bytes_; }

private:
    std::string bytes_;
};

template <class T>
void put(std::string& s, T v)
{
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    s.append(b, sizeof(T));
}

json number(double v)
{
    // Integral values (counts, levels) as JSON integers; the rest as doubles.
    if (std::abs(v) < 9.0e15 && v == std::floor(v))
        return json(static_cast<std::int64_t>(v));
    return json(v);
}

json vec3(const Eigen::Vector3f& v) { return json::array({double(v.x()), double(v.y()), double(v.z())}); }

void validate_mesh(const IndexedMesh* mesh, std::size_t index)
{
    const std::string which = "encode_gltf: mesh " + std::to_string(index);
    if (!mesh)
        throw InvalidArgument(which + " is null");
    if (mesh->triangles.empty())
        throw InvalidArgument(which + " has no triangles");
    const std::size_t n = mesh->n_vertices();
    if (n >= std::numeric_limits<std::uint32_t>::max())
        throw InvalidArgument(which + " has too many vertices for glTF indices");
    for (std::size_t i = 0; i < n; ++i)
        if (!mesh->positions[i].allFinite())
            throw InvalidArgument(which + ": vertex " + std::to_string(i) + " has a non-finite position");
    for (std::size_t f = 0; f < mesh->triangles.size(); ++f)
        for (const std::uint32_t v : mesh->triangles[f])
            if (v >= n)
                throw InvalidArgument(which + ": triangle " + std::to_string(f) + " references vertex " +
                                      std::to_string(v) + " but the mesh has " + std::to_string(n));
}

/// The grid of KHR_mesh_quantization positions: p = translation + scale * q.
struct Grid
{
    Eigen::Vector3f translation;
    float scale;
};

Grid quantization_grid(const IndexedMesh& mesh)
{
    const auto [lo, hi] = position_bounds(mesh.positions);
    Grid g;
    g.translation = ((lo.cast<double>() + hi.cast<double>()) * 0.5).cast<float>();
    const double extent = (hi - lo).cast<double>().maxCoeff();
    g.scale = extent > 0 ? static_cast<float>(extent / 65534.0) : 1.0f;
    return g;
}

std::int16_t quantize_coordinate(float p, float t, float s)
{
    const double q = std::nearbyint((double(p) - double(t)) / double(s));
    return static_cast<std::int16_t>(std::clamp(q, -32767.0, 32767.0));
}

/// A unit normal as normalized int16 (error 1/65534 per component, far
/// inside glTF's unit-length tolerance).
std::array<std::int16_t, 3> quantize_normal(const Eigen::Vector3f& n)
{
    std::array<std::int16_t, 3> q{};
    for (int k = 0; k < 3; ++k)
        q[std::size_t(k)] = static_cast<std::int16_t>(std::clamp(std::nearbyint(double(n[k]) * 32767.0), -32767.0, 32767.0));
    return q;
}

struct Encoder
{
    const GltfExportOptions& options;
    json accessors = json::array(), views = json::array(), meshes = json::array(), nodes = json::array();
    BinBuilder bin;

    int add_accessor(json a)
    {
        accessors.push_back(std::move(a));
        return int(accessors.size()) - 1;
    }

    json index_accessor(std::size_t count, std::size_t vertices)
    {
        json a;
        a["componentType"] = vertices <= 65535 ? kUnsignedShort : kUnsignedInt;
        a["count"] = count;
        a["type"] = "SCALAR";
        return a;
    }

    int add_indices(const std::vector<Triangle>& tris, std::size_t vertices)
    {
        std::string data;
        const bool small = vertices <= 65535;
        data.reserve(tris.size() * 3 * (small ? 2 : 4));
        for (const Triangle& t : tris)
            for (const std::uint32_t v : t) {
                if (small)
                    put(data, static_cast<std::uint16_t>(v));
                else
                    put(data, v);
            }
        const int view = bin.add(views, data.data(), data.size(), kElementArrayBuffer);
        return add_accessor(json{{"bufferView", view},
                                 {"componentType", small ? kUnsignedShort : kUnsignedInt},
                                 {"count", tris.size() * 3},
                                 {"type", "SCALAR"}});
    }

    /// KHR_mesh_quantization values losslessly in a KHR_draco_mesh_compression payload.
    json quantized_draco_primitive(const std::vector<std::array<std::int16_t, 3>>& qp,
                                   const std::vector<std::array<std::int16_t, 3>>& qn, const std::vector<Triangle>& tris)
    {
        const DracoEncoded enc = encode_draco_int16(qp, qn, tris, options.draco_options.compression_level);
        const DracoDecoded dec = decode_draco(enc.bytes, "Draco payload", enc.position_id, enc.normal_id);
        const auto [lo, hi] = position_bounds(dec.mesh.positions); // integral values
        const int view = bin.add(views, enc.bytes.data(), enc.bytes.size(), 0);
        auto ints = [](const Eigen::Vector3f& v) {
            return json::array({std::lround(v.x()), std::lround(v.y()), std::lround(v.z())});
        };
        json attributes, draco_attributes{{"POSITION", enc.position_id}};
        attributes["POSITION"] = add_accessor(json{{"componentType", kShort},
                                                   {"count", dec.mesh.n_vertices()},
                                                   {"type", "VEC3"},
                                                   {"max", ints(hi)},
                                                   {"min", ints(lo)}});
        if (!qn.empty()) {
            attributes["NORMAL"] = add_accessor(json{{"componentType", kShort},
                                                     {"normalized", true},
                                                     {"count", dec.mesh.n_vertices()},
                                                     {"type", "VEC3"}});
            draco_attributes["NORMAL"] = enc.normal_id;
        }
        json prim;
        prim["attributes"] = attributes;
        prim["indices"] = add_accessor(index_accessor(dec.mesh.n_faces() * 3, dec.mesh.n_vertices()));
        prim["extensions"] =
            json{{"KHR_draco_mesh_compression", json{{"bufferView", view}, {"attributes", draco_attributes}}}};
        return prim;
    }

    /// The primitive for `mesh`; fills `node` with a dequantizing transform when quantizing.
    json primitive(const IndexedMesh& mesh, json& node)
    {
        const std::vector<Eigen::Vector3f> normals =
            options.normals ? area_weighted_normals(mesh) : std::vector<Eigen::Vector3f>{};
        json prim;
        json attributes;
        if (options.draco && !options.quantize) {
            const DracoEncoded enc = encode_draco(mesh, normals, options.draco_options);
            // Decode our own payload: the accessors must describe what a client gets back.
            const DracoDecoded dec = decode_draco(enc.bytes, "Draco payload", enc.position_id, enc.normal_id);
            const int view = bin.add(views, enc.bytes.data(), enc.bytes.size(), 0);
            const auto [lo, hi] = position_bounds(dec.mesh.positions);
            attributes["POSITION"] = add_accessor(json{{"componentType", kFloat},
                                                       {"count", dec.mesh.n_vertices()},
                                                       {"type", "VEC3"},
                                                       {"max", vec3(hi)},
                                                       {"min", vec3(lo)}});
            json draco_attributes{{"POSITION", enc.position_id}};
            if (!normals.empty()) {
                attributes["NORMAL"] = add_accessor(
                    json{{"componentType", kFloat}, {"count", dec.mesh.n_vertices()}, {"type", "VEC3"}});
                draco_attributes["NORMAL"] = enc.normal_id;
            }
            prim["attributes"] = attributes;
            prim["indices"] = add_accessor(index_accessor(dec.mesh.n_faces() * 3, dec.mesh.n_vertices()));
            prim["extensions"] = json{
                {"KHR_draco_mesh_compression", json{{"bufferView", view}, {"attributes", draco_attributes}}}};
            return prim;
        }
        const std::size_t n = mesh.n_vertices();
        if (options.quantize) {
            const Grid g = quantization_grid(mesh);
            std::vector<std::array<std::int16_t, 3>> qp(n), qn;
            for (std::size_t i = 0; i < n; ++i)
                for (int k = 0; k < 3; ++k)
                    qp[i][std::size_t(k)] = quantize_coordinate(mesh.positions[i][k], g.translation[k], g.scale);
            for (const auto& v : normals)
                qn.push_back(quantize_normal(v));
            node["translation"] = vec3(g.translation);
            node["scale"] = json::array({double(g.scale), double(g.scale), double(g.scale)});
            if (options.draco)
                return quantized_draco_primitive(qp, qn, mesh.triangles);
            std::array<std::int16_t, 3> lo{32767, 32767, 32767}, hi{-32767, -32767, -32767};
            std::string data;
            data.reserve(n * 8);
            for (const auto& q : qp) {
                for (std::size_t k = 0; k < 3; ++k) {
                    lo[k] = std::min(lo[k], q[k]);
                    hi[k] = std::max(hi[k], q[k]);
                    put(data, q[k]);
                }
                put(data, std::int16_t{0}); // pad each element to 4 bytes
            }
            attributes["POSITION"] =
                add_accessor(json{{"bufferView", bin.add(views, data.data(), data.size(), kArrayBuffer, 8)},
                                  {"componentType", kShort},
                                  {"count", n},
                                  {"type", "VEC3"},
                                  {"max", json::array({hi[0], hi[1], hi[2]})},
                                  {"min", json::array({lo[0], lo[1], lo[2]})}});
            if (!qn.empty()) {
                std::string nd;
                nd.reserve(n * 8);
                for (const auto& q : qn) {
                    for (const std::int16_t c : q)
                        put(nd, c);
                    put(nd, std::int16_t{0}); // pad each element to 4 bytes
                }
                attributes["NORMAL"] =
                    add_accessor(json{{"bufferView", bin.add(views, nd.data(), nd.size(), kArrayBuffer, 8)},
                                      {"componentType", kShort},
                                      {"normalized", true},
                                      {"count", n},
                                      {"type", "VEC3"}});
            }
        } else {
            const auto [lo, hi] = position_bounds(mesh.positions);
            std::string data;
            data.reserve(n * 12);
            for (const auto& p : mesh.positions)
                for (int k = 0; k < 3; ++k)
                    put(data, p[k]);
            attributes["POSITION"] =
                add_accessor(json{{"bufferView", bin.add(views, data.data(), data.size(), kArrayBuffer)},
                                  {"componentType", kFloat},
                                  {"count", n},
                                  {"type", "VEC3"},
                                  {"max", vec3(hi)},
                                  {"min", vec3(lo)}});
            if (!normals.empty()) {
                std::string nd;
                nd.reserve(n * 12);
                for (const auto& v : normals)
                    for (int k = 0; k < 3; ++k)
                        put(nd, v[k]);
                attributes["NORMAL"] =
                    add_accessor(json{{"bufferView", bin.add(views, nd.data(), nd.size(), kArrayBuffer)},
                                      {"componentType", kFloat},
                                      {"count", n},
                                      {"type", "VEC3"}});
            }
        }
        prim["attributes"] = attributes;
        prim["indices"] = add_indices(mesh.triangles, n);
        return prim;
    }
};

std::string glb_container(const std::string& json_text, const std::string& bin)
{
    std::string j = json_text;
    j.resize((j.size() + 3) / 4 * 4, ' ');
    const std::uint64_t total = 12 + 8 + j.size() + (bin.empty() ? 0 : 8 + bin.size());
    if (total > std::numeric_limits<std::uint32_t>::max())
        throw InvalidArgument("encode_gltf: a GLB cannot hold " + std::to_string(total) + " bytes (limit 2^32 - 1)");
    std::string out;
    out.reserve(static_cast<std::size_t>(total));
    put(out, std::uint32_t{0x46546C67});
    put(out, std::uint32_t{2});
    put(out, static_cast<std::uint32_t>(total));
    put(out, static_cast<std::uint32_t>(j.size()));
    put(out, std::uint32_t{0x4E4F534A});
    out += j;
    if (!bin.empty()) {
        put(out, static_cast<std::uint32_t>(bin.size()));
        put(out, std::uint32_t{0x004E4942});
        out += bin;
    }
    return out;
}

/// `name` as a relative URI reference (RFC 3986: unreserved bytes kept, the rest %XX).
std::string uri_escape(const std::string& name)
{
    std::string out;
    static constexpr char hex[] = "0123456789ABCDEF";
    for (const char ch : name) {
        const auto c = static_cast<unsigned char>(ch);
        if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~') {
            out += ch;
        } else {
            out += '%';
            out += hex[c >> 4];
            out += hex[c & 15];
        }
    }
    return out;
}

} // namespace

double gltf_quantization_step(const IndexedMesh& mesh)
{
    if (mesh.positions.empty())
        return 0;
    const auto [lo, hi] = position_bounds(mesh.positions);
    return (hi - lo).cast<double>().maxCoeff() / 65534.0;
}

GltfBytes encode_gltf(const GltfDocument& doc, const GltfExportOptions& options, const std::string& bin_uri)
{
    if (doc.meshes.empty())
        throw InvalidArgument("encode_gltf: no meshes");
    for (std::size_t i = 0; i < doc.meshes.size(); ++i)
        validate_mesh(doc.meshes[i].mesh, i);
    if (doc.lod) {
        if (!doc.screen_coverage.empty() && doc.screen_coverage.size() != doc.meshes.size())
            throw InvalidArgument("encode_gltf: one screen coverage per level is needed");
        for (std::size_t i = 0; i < doc.screen_coverage.size(); ++i) {
            const double c = doc.screen_coverage[i];
            if (!(c >= 0 && c <= 1) || (i > 0 && c > doc.screen_coverage[i - 1]))
                throw InvalidArgument("encode_gltf: screen coverage must be non-increasing values in [0, 1]");
        }
    }

    Encoder enc{options, json::array(), json::array(), json::array(), json::array(), BinBuilder{}};
    for (std::size_t i = 0; i < doc.meshes.size(); ++i) {
        const GltfMeshEntry& e = doc.meshes[i];
        json node;
        if (!e.name.empty())
            node["name"] = e.name;
        node["mesh"] = i;
        json prim = enc.primitive(*e.mesh, node);
        json mesh;
        if (!e.name.empty())
            mesh["name"] = e.name;
        mesh["primitives"] = json::array({std::move(prim)});
        if (!e.extras.empty()) {
            json extras = json::object();
            for (const auto& [k, v] : e.extras)
                extras[k] = number(v);
            mesh["extras"] = std::move(extras);
        }
        enc.meshes.push_back(std::move(mesh));
        enc.nodes.push_back(std::move(node));
    }

    json scene_nodes = json::array();
    if (doc.lod && doc.meshes.size() > 1) {
        json ids = json::array();
        for (std::size_t i = 1; i < doc.meshes.size(); ++i)
            ids.push_back(i);
        enc.nodes[0]["extensions"] = json{{"MSFT_lod", json{{"ids", ids}}}};
        if (!doc.screen_coverage.empty()) {
            json cov = json::array();
            for (const double c : doc.screen_coverage)
                cov.push_back(c);
            enc.nodes[0]["extras"] = json{{"MSFT_screencoverage", cov}};
        }
        scene_nodes.push_back(0);
    } else {
        for (std::size_t i = 0; i < doc.meshes.size(); ++i)
            scene_nodes.push_back(i);
    }

    json used = json::array(), required = json::array();
    if (options.draco) {
        used.push_back("KHR_draco_mesh_compression");
        required.push_back("KHR_draco_mesh_compression");
    }
    if (options.quantize) {
        used.push_back("KHR_mesh_quantization");
        required.push_back("KHR_mesh_quantization");
    }
    if (doc.lod && doc.meshes.size() > 1)
        used.push_back("MSFT_lod");

    json root;
    root["asset"] = json{{"generator", "meshres 0.1"}, {"version", "2.0"}};
    if (!used.empty())
        root["extensionsUsed"] = used;
    if (!required.empty())
        root["extensionsRequired"] = required;
    root["scene"] = 0;
    root["scenes"] = json::array({json{{"nodes", scene_nodes}}});
    root["nodes"] = std::move(enc.nodes);
    root["meshes"] = std::move(enc.meshes);
    root["accessors"] = std::move(enc.accessors);
    root["bufferViews"] = std::move(enc.views);
    json buffer{{"byteLength", enc.bin.bytes().size()}};
    if (!options.binary)
        buffer["uri"] = bin_uri;
    root["buffers"] = json::array({std::move(buffer)});

    GltfBytes out;
    if (options.binary) {
        out.main = glb_container(root.dump(-1, ' ', false, json::error_handler_t::replace), enc.bin.bytes());
    } else {
        out.main = root.dump(1, ' ', false, json::error_handler_t::replace) + "\n";
        out.bin = enc.bin.bytes();
    }
    return out;
}

std::vector<std::uint64_t> write_gltf(OutputFiles& files, const std::filesystem::path& path, const GltfDocument& doc,
                                      GltfExportOptions options)
{
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext != ".glb" && ext != ".gltf")
        throw InvalidArgument("write_gltf: " + path.string() + ": expected a .glb or .gltf extension");
    options.binary = ext == ".glb";
    if (options.binary)
        return {files.add(path, encode_gltf(doc, options).main)};
    std::filesystem::path bin_path = path;
    bin_path.replace_extension(".bin");
    const GltfBytes bytes = encode_gltf(doc, options, uri_escape(bin_path.filename().string()));
    const std::uint64_t bin = files.add(bin_path, bytes.bin); // renamed first: a .gltf never points at a missing .bin
    return {bin, files.add(path, bytes.main)};
}

void write_gltf(const std::filesystem::path& path, const GltfDocument& doc, GltfExportOptions options)
{
    OutputFiles files;
    write_gltf(files, path, doc, std::move(options));
    files.commit();
}

} // namespace meshres
