// Copyright meshres developers. MIT licence.
// glTF / GLB reader: container and JSON-depth checks, tinygltf for parsing,
// then our own bounds-checked walk of scenes, nodes, accessors and indices.

#include "core/error.h"
#include "core/io/draco_io.h"
#include "core/io/gltf_io.h"
#include "core/io/readers.h"
#include "core/io/tinygltf_config.h"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include <sys/stat.h>

namespace meshres {

namespace {

constexpr std::uint32_t kGlbMagic = 0x46546C67; // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;
constexpr std::uint32_t kChunkBin = 0x004E4942;
constexpr int kMaxJsonDepth = 64;

std::uint32_t le32(std::string_view d, std::size_t at)
{
    const auto b = [&](std::size_t i) { return std::uint32_t(static_cast<unsigned char>(d[at + i])); };
    return b(0) | (b(1) << 8) | (b(2) << 16) | (b(3) << 24);
}

/// The GLB container, checked completely so tinygltf only ever sees a
/// well-formed header and chunk table. Returns the JSON chunk.
std::string_view check_glb(std::string_view d, const std::string& name)
{
    if (d.size() < 12)
        throw InputError(name, "truncated GLB: " + std::to_string(d.size()) + " bytes, less than the 12-byte header");
    if (le32(d, 0) != kGlbMagic)
        throw InputError(name, "not a GLB file (no 'glTF' magic)");
    if (le32(d, 4) != 2)
        throw InputError(name, "GLB version " + std::to_string(le32(d, 4)) + " is not supported (only 2)");
    const std::uint64_t length = le32(d, 8);
    if (length > d.size())
        throw InputError(name, "truncated GLB: the header says " + std::to_string(length) + " bytes but the file has " +
                                   std::to_string(d.size()));
    if (length < 20)
        throw InputError(name, "GLB of " + std::to_string(length) + " bytes has no room for a JSON chunk");
    const std::uint64_t json_length = le32(d, 12);
    if (le32(d, 16) != kChunkJson)
        throw InputError(name, "the first GLB chunk is not JSON");
    if (json_length == 0 || 20 + json_length > length)
        throw InputError(name, "truncated GLB: the JSON chunk of " + std::to_string(json_length) +
                                   " bytes does not fit in " + std::to_string(length));
    const std::uint64_t bin_at = 20 + json_length;
    if (bin_at % 4 != 0)
        throw InputError(name, "the GLB JSON chunk is not padded to 4 bytes");
    if (bin_at < length) {
        if (bin_at + 8 > length)
            throw InputError(name, "truncated GLB: incomplete header of the second chunk");
        const std::uint64_t bin_length = le32(d, static_cast<std::size_t>(bin_at));
        if (le32(d, static_cast<std::size_t>(bin_at + 4)) != kChunkBin)
            throw InputError(name, "the second GLB chunk is not BIN");
        if (bin_at + 8 + bin_length > length)
            throw InputError(name, "truncated GLB: the BIN chunk of " + std::to_string(bin_length) +
                                       " bytes does not fit in " + std::to_string(length));
        if (bin_length % 4 != 0)
            throw InputError(name, "the GLB BIN chunk is not padded to 4 bytes");
    }
    return d.substr(20, static_cast<std::size_t>(json_length));
}

/// tinygltf turns every JSON value into its own recursive structures; a deep
/// nest of arrays would overflow the stack, so refuse it first.
void check_json_depth(std::string_view json, const std::string& name)
{
    int depth = 0;
    bool in_string = false, escaped = false;
    for (const char c : json) {
        if (in_string) {
            if (escaped)
                escaped = false;
            else if (c == '\\')
                escaped = true;
            else if (c == '"')
                in_string = false;
            continue;
        }
        if (c == '"') {
            in_string = true;
        } else if (c == '[' || c == '{') {
            if (++depth > kMaxJsonDepth)
                throw InputError(name, "glTF JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
}

/// A tinygltf message made safe for ours: first line, printable, bounded.
std::string clean_message(const std::string& msg)
{
    std::string line = msg.substr(0, msg.find('\n'));
    std::string out;
    for (const char ch : line) {
        const auto c = static_cast<unsigned char>(ch);
        out += (c >= 0x20 && c < 0x7f) ? ch : '?';
        if (out.size() >= 200) {
            out += "...";
            break;
        }
    }
    return out.empty() ? "unknown error" : out;
}

/// tinygltf 2.7 rejects an indices accessor without a buffer view, which is
/// exactly what KHR_draco_mesh_compression primitives have (the indices are in
/// the Draco payload). Such primitives lose their "indices" before tinygltf
/// sees the JSON; we take the indices from Draco anyway. Returns the JSON to
/// parse (unchanged when there is nothing to do or it does not parse: then
/// tinygltf reports the error).
std::string strip_draco_indices(std::string_view json_text)
{
    if (json_text.find("KHR_draco_mesh_compression") == std::string_view::npos)
        return std::string(json_text);
    nlohmann::json j = nlohmann::json::parse(json_text.begin(), json_text.end(), nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("meshes") || !j["meshes"].is_array())
        return std::string(json_text);
    bool changed = false;
    for (auto& mesh : j["meshes"]) {
        if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array())
            continue;
        for (auto& prim : mesh["primitives"]) {
            if (prim.is_object() && prim.contains("extensions") && prim["extensions"].is_object() &&
                prim["extensions"].contains("KHR_draco_mesh_compression") && prim.contains("indices")) {
                prim.erase("indices");
                changed = true;
            }
        }
    }
    return changed ? j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) : std::string(json_text);
}

/// A GLB with its JSON chunk replaced (the container is already checked).
std::string replace_glb_json(std::string_view glb, std::string_view old_json, std::string json_text)
{
    json_text.resize((json_text.size() + 3) / 4 * 4, ' ');
    const std::size_t rest_at = 20 + old_json.size();
    const std::uint64_t length = le32(glb, 8);
    const std::string_view rest = glb.substr(rest_at, static_cast<std::size_t>(length) - rest_at);
    std::string out;
    auto put32 = [&](std::uint64_t v) {
        for (int i = 0; i < 4; ++i)
            out += static_cast<char>((v >> (8 * i)) & 0xff);
    };
    put32(kGlbMagic);
    put32(2);
    put32(20 + json_text.size() + rest.size());
    put32(json_text.size());
    put32(kChunkJson);
    out += json_text;
    out += rest;
    return out;
}

// ---- file system callbacks for external buffers -------------------------

struct FsContext
{
    bool allowed = false; ///< false for in-memory input: nothing external
    std::uint64_t max_bytes = 0; ///< for all external files together
    std::uint64_t read_bytes = 0;
};

bool fs_exists(const std::string& path, void* user)
{
    const auto* ctx = static_cast<const FsContext*>(user);
    struct stat st {};
    return ctx->allowed && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string fs_expand(const std::string& path, void*) { return path; }

bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user)
{
    auto* ctx = static_cast<FsContext*>(user);
    struct stat st {};
    if (!ctx->allowed || ::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
        if (err)
            *err += "cannot read external file " + path + "\n";
        return false;
    }
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (size > ctx->max_bytes - ctx->read_bytes) {
        if (err)
            *err += "external file " + path + " takes the external files over the limit (ReadOptions::max_file_bytes)\n";
        return false;
    }
    ctx->read_bytes += size;
    std::ifstream f(path, std::ios::binary);
    out->resize(static_cast<std::size_t>(st.st_size));
    if (!out->empty())
        f.read(reinterpret_cast<char*>(out->data()), static_cast<std::streamsize>(out->size()));
    if (!f) {
        if (err)
            *err += "cannot read external file " + path + "\n";
        return false;
    }
    return true;
}

bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*)
{
    if (err)
        *err += "writing is not supported\n";
    return false;
}

bool ignore_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                  void*)
{
    return true; // geometry only: images are never decoded
}

// ---- accessors ------------------------------------------------------------

std::size_t component_size(int type)
{
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
    }
}

/// A bounds-checked view of an accessor's elements.
struct AccessorView
{
    const unsigned char* base = nullptr;
    std::size_t stride = 0, count = 0;
    int component = 0;
    bool normalized = false;

    const unsigned char* at(std::size_t i) const { return base + i * stride; }
};

/// One component as a number, dequantized as glTF's `normalized` says.
double read_component(const unsigned char* p, int type, bool normalized)
{
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float f;
        std::memcpy(&f, p, 4);
        return f;
    }
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
        const double v = static_cast<std::int8_t>(*p);
        return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? *p / 255.0 : *p;
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
        std::int16_t s;
        std::memcpy(&s, p, 2);
        return normalized ? std::max(s / 32767.0, -1.0) : s;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        std::uint16_t s;
        std::memcpy(&s, p, 2);
        return normalized ? s / 65535.0 : s;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        std::uint32_t u;
        std::memcpy(&u, p, 4);
        return u;
    }
    default: return 0;
    }
}

/// Scale that `normalized` applies to a component type (1 when not normalized).
double normalization_scale(int type, bool normalized)
{
    if (!normalized)
        return 1.0;
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return 1.0 / 127.0;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1.0 / 255.0;
    case TINYGLTF_COMPONENT_TYPE_SHORT: return 1.0 / 32767.0;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 1.0 / 65535.0;
    default: return 1.0;
    }
}

class SceneReader
{
public:
    SceneReader(const tinygltf::Model& model, const std::string& name, std::uint64_t budget)
        : m_(model), name_(name), budget_(budget)
    {
    }

    IndexedMesh run()
    {
        std::vector<int> roots;
        if (!m_.scenes.empty()) {
            const int s = m_.defaultScene >= 0 ? m_.defaultScene : 0;
            if (s >= int(m_.scenes.size()))
                fail("the default scene " + std::to_string(s) + " does not exist");
            roots = m_.scenes[std::size_t(s)].nodes;
        } else {
            std::vector<char> is_child(m_.nodes.size(), 0);
            for (const auto& n : m_.nodes)
                for (const int c : n.children)
                    if (c >= 0 && std::size_t(c) < m_.nodes.size())
                        is_child[std::size_t(c)] = 1;
            for (std::size_t i = 0; i < m_.nodes.size(); ++i)
                if (!is_child[i])
                    roots.push_back(int(i));
        }
        visit(roots);
        if (out_.triangles.empty())
            fail(skipped_.empty() ? std::string("no triangle primitives in the default scene")
                                  : "no triangle primitives in the default scene (" + skipped_ + ")");
        return std::move(out_);
    }

private:
    [[noreturn]] void fail(const std::string& what) const { throw InputError(name_, what); }

    const tinygltf::Node& node(int i, const std::string& from) const
    {
        if (i < 0 || std::size_t(i) >= m_.nodes.size())
            fail(from + " refers to node " + std::to_string(i) + ", which does not exist");
        return m_.nodes[std::size_t(i)];
    }

    Eigen::Matrix4d local_matrix(const tinygltf::Node& n, int index) const
    {
        const std::string where = "node " + std::to_string(index);
        auto finite = [&](const std::vector<double>& v, const char* what) {
            for (const double x : v)
                if (!std::isfinite(x))
                    fail(where + ": non-finite " + what);
        };
        if (!n.matrix.empty()) {
            if (n.matrix.size() != 16)
                fail(where + ": matrix has " + std::to_string(n.matrix.size()) + " numbers, not 16");
            finite(n.matrix, "matrix");
            Eigen::Matrix4d mat;
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r)
                    mat(r, c) = n.matrix[std::size_t(c * 4 + r)]; // column-major
            return mat;
        }
        Eigen::Affine3d t = Eigen::Affine3d::Identity();
        if (!n.translation.empty()) {
            if (n.translation.size() != 3)
                fail(where + ": translation must have 3 numbers");
            finite(n.translation, "translation");
            t.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
        }
        if (!n.rotation.empty()) {
            if (n.rotation.size() != 4)
                fail(where + ": rotation must have 4 numbers");
            finite(n.rotation, "rotation");
            Eigen::Quaterniond q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
            if (!(q.norm() > 0))
                fail(where + ": rotation quaternion is zero");
            t.rotate(q.normalized());
        }
        if (!n.scale.empty()) {
            if (n.scale.size() != 3)
                fail(where + ": scale must have 3 numbers");
            finite(n.scale, "scale");
            t.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
        }
        return t.matrix();
    }

    void visit(const std::vector<int>& roots)
    {
        std::vector<char> seen(m_.nodes.size(), 0);
        struct Item
        {
            int node;
            Eigen::Matrix4d parent;
        };
        std::vector<Item> stack;
        for (auto it = roots.rbegin(); it != roots.rend(); ++it)
            stack.push_back({*it, Eigen::Matrix4d::Identity()});
        while (!stack.empty()) {
            const Item item = stack.back();
            stack.pop_back();
            const tinygltf::Node& n = node(item.node, "the scene");
            if (seen[std::size_t(item.node)])
                fail("node " + std::to_string(item.node) + " is reached twice (the node hierarchy must be a tree)");
            seen[std::size_t(item.node)] = 1;
            const Eigen::Matrix4d world = item.parent * local_matrix(n, item.node);
            if (!world.allFinite())
                fail("node " + std::to_string(item.node) + ": the composed transform is not finite");
            if (n.mesh >= 0) {
                if (std::size_t(n.mesh) >= m_.meshes.size())
                    fail("node " + std::to_string(item.node) + " refers to mesh " + std::to_string(n.mesh) +
                         ", which does not exist");
                const auto& mesh = m_.meshes[std::size_t(n.mesh)];
                for (std::size_t p = 0; p < mesh.primitives.size(); ++p)
                    add_primitive(mesh.primitives[p], world,
                                  "mesh " + std::to_string(n.mesh) + " primitive " + std::to_string(p));
            }
            for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) {
                node(*c, "node " + std::to_string(item.node));
                stack.push_back({*c, world});
            }
        }
    }

    AccessorView accessor(int index, const std::string& what) const
    {
        if (index < 0 || std::size_t(index) >= m_.accessors.size())
            fail(what + ": accessor " + std::to_string(index) + " does not exist");
        const tinygltf::Accessor& a = m_.accessors[std::size_t(index)];
        const std::string an = what + ": accessor " + std::to_string(index);
        if (a.sparse.isSparse)
            fail(an + " is sparse, which is not supported");
        if (a.bufferView < 0)
            fail(an + " has no buffer view (no data)");
        if (std::size_t(a.bufferView) >= m_.bufferViews.size())
            fail(an + " refers to buffer view " + std::to_string(a.bufferView) + ", which does not exist");
        const tinygltf::BufferView& bv = m_.bufferViews[std::size_t(a.bufferView)];
        if (bv.buffer < 0 || std::size_t(bv.buffer) >= m_.buffers.size())
            fail(an + ": buffer view " + std::to_string(a.bufferView) + " refers to a buffer that does not exist");
        const std::vector<unsigned char>& buf = m_.buffers[std::size_t(bv.buffer)].data;
        const std::size_t cs = component_size(a.componentType);
        if (cs == 0)
            fail(an + " has unsupported component type " + std::to_string(a.componentType));
        const int nc = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
        if (nc <= 0)
            fail(an + " has an unsupported type");
        const std::size_t elem = cs * std::size_t(nc);
        if (a.count == 0)
            fail(an + " is empty (count 0)");
        const std::size_t stride = bv.byteStride ? bv.byteStride : elem;
        if (stride < elem)
            fail(an + ": byteStride " + std::to_string(stride) + " is smaller than an element (" +
                 std::to_string(elem) + " bytes)");
        if (bv.byteOffset > buf.size() || bv.byteLength > buf.size() - bv.byteOffset)
            fail(an + ": buffer view " + std::to_string(a.bufferView) + " (bytes " + std::to_string(bv.byteOffset) +
                 " + " + std::to_string(bv.byteLength) + ") exceeds its buffer of " + std::to_string(buf.size()) +
                 " bytes");
        if (a.byteOffset > bv.byteLength || elem > bv.byteLength - a.byteOffset)
            fail(an + ": byteOffset " + std::to_string(a.byteOffset) + " leaves no room for an element in buffer view " +
                 std::to_string(a.bufferView));
        const std::size_t avail = bv.byteLength - a.byteOffset;
        if (a.count - 1 > (avail - elem) / stride)
            fail(an + ": " + std::to_string(a.count) + " elements of " + std::to_string(stride) +
                 " bytes do not fit in buffer view " + std::to_string(a.bufferView) + " (" +
                 std::to_string(bv.byteLength) + " bytes)");
        AccessorView v;
        v.base = buf.data() + bv.byteOffset + a.byteOffset;
        v.stride = stride;
        v.count = a.count;
        v.component = a.componentType;
        v.normalized = a.normalized;
        return v;
    }

    const tinygltf::Accessor& position_accessor(const tinygltf::Primitive& p, const std::string& where) const
    {
        const auto it = p.attributes.find("POSITION");
        if (it == p.attributes.end())
            fail(where + ": no POSITION attribute");
        if (it->second < 0 || std::size_t(it->second) >= m_.accessors.size())
            fail(where + ": POSITION accessor " + std::to_string(it->second) + " does not exist");
        const tinygltf::Accessor& a = m_.accessors[std::size_t(it->second)];
        if (a.type != TINYGLTF_TYPE_VEC3)
            fail(where + ": POSITION accessor " + std::to_string(it->second) + " is not VEC3");
        if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT || component_size(a.componentType) == 0)
            fail(where + ": POSITION accessor has unsupported component type " + std::to_string(a.componentType));
        return a;
    }

    void reserve(std::size_t vertices, std::size_t triangles)
    {
        const std::uint64_t bytes = (std::uint64_t(out_.positions.size()) + vertices) * sizeof(Eigen::Vector3f) +
                                    (std::uint64_t(out_.triangles.size()) + triangles) * sizeof(Triangle);
        if (bytes > budget_)
            fail("the merged mesh would need more than " + std::to_string(budget_) +
                 " bytes (too many instances of its meshes)");
        if (out_.positions.size() + vertices > std::numeric_limits<std::uint32_t>::max())
            fail("more than 2^32 - 1 vertices in total");
    }

    void add_primitive(const tinygltf::Primitive& p, const Eigen::Matrix4d& world, const std::string& where)
    {
        const int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
        if (mode <= TINYGLTF_MODE_LINE_STRIP) {
            static const char* names[] = {"POINTS", "LINES", "LINE_LOOP", "LINE_STRIP"};
            if (skipped_.empty())
                skipped_ = where + " has mode " + std::to_string(mode) + " (" + names[mode] +
                           "), which is not a triangle mode";
            return;
        }
        if (mode > TINYGLTF_MODE_TRIANGLE_FAN)
            fail(where + ": unknown primitive mode " + std::to_string(mode));

        std::vector<Eigen::Vector3d> local;
        std::vector<std::uint32_t> indices;
        const tinygltf::Accessor& pa = position_accessor(p, where);
        if (const auto d = p.extensions.find("KHR_draco_mesh_compression"); d != p.extensions.end()) {
            if (mode != TINYGLTF_MODE_TRIANGLES)
                fail(where + ": KHR_draco_mesh_compression with mode " + std::to_string(mode) + " is not supported");
            read_draco(d->second, pa, where, local, indices);
        } else {
            const AccessorView pos = accessor(p.attributes.at("POSITION"), where + " POSITION");
            reserve(pos.count, 0);
            const std::size_t cs = component_size(pos.component);
            local.resize(pos.count);
            for (std::size_t i = 0; i < pos.count; ++i)
                for (int k = 0; k < 3; ++k)
                    local[i][k] = read_component(pos.at(i) + std::size_t(k) * cs, pos.component, pos.normalized);
            if (p.indices >= 0) {
                const std::string iw = where + " indices";
                const AccessorView idx = accessor(p.indices, iw); // checks the index first
                if (m_.accessors[std::size_t(p.indices)].type != TINYGLTF_TYPE_SCALAR ||
                    (idx.component != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                     idx.component != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                     idx.component != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
                    fail(iw + ": must be SCALAR unsigned byte, short or int");
                indices.resize(idx.count);
                for (std::size_t i = 0; i < idx.count; ++i) {
                    const auto v = static_cast<std::uint64_t>(read_component(idx.at(i), idx.component, false));
                    if (v >= pos.count)
                        fail(iw + ": index " + std::to_string(v) + " at position " + std::to_string(i) +
                             " is out of range (" + std::to_string(pos.count) + " vertices)");
                    indices[i] = static_cast<std::uint32_t>(v);
                }
            } else {
                indices.resize(pos.count);
                for (std::size_t i = 0; i < pos.count; ++i)
                    indices[i] = static_cast<std::uint32_t>(i);
            }
        }

        std::vector<Triangle> tris;
        const std::size_t n = indices.size();
        if (mode == TINYGLTF_MODE_TRIANGLES) {
            if (n % 3 != 0)
                fail(where + ": " + std::to_string(n) + " indices is not a multiple of 3");
            tris.resize(n / 3);
            for (std::size_t t = 0; t < n / 3; ++t)
                tris[t] = {indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]};
        } else if (n >= 3) {
            tris.resize(n - 2);
            for (std::size_t i = 0; i + 2 < n; ++i) {
                if (mode == TINYGLTF_MODE_TRIANGLE_STRIP)
                    tris[i] = i % 2 == 0 ? Triangle{indices[i], indices[i + 1], indices[i + 2]}
                                         : Triangle{indices[i + 1], indices[i], indices[i + 2]};
                else
                    tris[i] = {indices[i + 1], indices[i + 2], indices[0]};
            }
        }
        reserve(local.size(), tris.size());

        const bool flip = world.topLeftCorner<3, 3>().determinant() < 0;
        const auto offset = static_cast<std::uint32_t>(out_.positions.size());
        for (std::size_t i = 0; i < local.size(); ++i) {
            const Eigen::Vector3d w = (world * local[i].homogeneous()).head<3>();
            for (int k = 0; k < 3; ++k)
                if (!std::isfinite(w[k]) || std::abs(w[k]) > std::numeric_limits<float>::max())
                    fail(where + ": vertex " + std::to_string(i) + " is not finite in float after its transform");
            out_.positions.push_back(w.cast<float>());
        }
        for (Triangle t : tris) {
            if (flip)
                std::swap(t[1], t[2]);
            out_.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
        }
    }

    void read_draco(const tinygltf::Value& ext, const tinygltf::Accessor& position, const std::string& where,
                    std::vector<Eigen::Vector3d>& local, std::vector<std::uint32_t>& indices)
    {
        const std::string dw = where + " KHR_draco_mesh_compression";
        if (!ext.IsObject() || !ext.Get("bufferView").IsInt() || !ext.Get("attributes").IsObject() ||
            !ext.Get("attributes").Get("POSITION").IsInt())
            fail(dw + ": needs an integer bufferView and attributes.POSITION");
        const int view = ext.Get("bufferView").GetNumberAsInt();
        const int pos_id = ext.Get("attributes").Get("POSITION").GetNumberAsInt();
        if (view < 0 || std::size_t(view) >= m_.bufferViews.size())
            fail(dw + ": buffer view " + std::to_string(view) + " does not exist");
        const tinygltf::BufferView& bv = m_.bufferViews[std::size_t(view)];
        if (bv.buffer < 0 || std::size_t(bv.buffer) >= m_.buffers.size())
            fail(dw + ": buffer view " + std::to_string(view) + " refers to a buffer that does not exist");
        const std::vector<unsigned char>& buf = m_.buffers[std::size_t(bv.buffer)].data;
        if (bv.byteOffset > buf.size() || bv.byteLength > buf.size() - bv.byteOffset)
            fail(dw + ": buffer view " + std::to_string(view) + " exceeds its buffer");
        if (pos_id < 0)
            fail(dw + ": negative POSITION attribute id");
        const std::string_view bytes(reinterpret_cast<const char*>(buf.data()) + bv.byteOffset, bv.byteLength);
        DracoDecoded d = decode_draco(bytes, name_ + ": " + dw, pos_id);
        reserve(d.mesh.n_vertices(), d.mesh.n_faces());
        // The accessor says how the decoded values are to be read (KHR_mesh_quantization).
        const double scale = normalization_scale(position.componentType, position.normalized);
        local.resize(d.mesh.n_vertices());
        for (std::size_t i = 0; i < local.size(); ++i)
            local[i] = d.mesh.positions[i].cast<double>() * scale;
        indices.resize(d.mesh.n_faces() * 3);
        for (std::size_t f = 0; f < d.mesh.n_faces(); ++f)
            for (int k = 0; k < 3; ++k)
                indices[3 * f + std::size_t(k)] = d.mesh.triangles[f][std::size_t(k)];
    }

    const tinygltf::Model& m_;
    const std::string& name_;
    std::uint64_t budget_;
    IndexedMesh out_;
    std::string skipped_;
};

} // namespace

IndexedMesh read_gltf(std::string_view data, bool binary, const std::string& name,
                      const std::filesystem::path& base_dir, const ReadOptions& options)
{
    if (data.empty())
        throw InputError(name, "file is empty");
    if (data.size() > std::numeric_limits<std::uint32_t>::max())
        throw InputError(name, "glTF assets of 4 GiB or more are not supported");
    const std::string_view json = binary ? check_glb(data, name) : data;
    check_json_depth(json, name);
    std::string patched = strip_draco_indices(json);
    if (patched != json)
        patched = binary ? replace_glb_json(data, json, std::move(patched)) : std::move(patched);
    else
        patched.clear();
    if (!patched.empty())
        data = patched;

    FsContext ctx;
    ctx.allowed = !base_dir.empty();
    ctx.max_bytes = options.max_file_bytes;
    tinygltf::FsCallbacks fs{};
    fs.FileExists = &fs_exists;
    fs.ExpandFilePath = &fs_expand;
    fs.ReadWholeFile = &fs_read;
    fs.WriteWholeFile = &fs_write;
    fs.user_data = &ctx;

    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks(fs);
    loader.SetImageLoader(&ignore_image, nullptr);
    tinygltf::Model model;
    std::string err, warn;
    const std::string base = base_dir.empty() ? std::string() : base_dir.string();
    bool ok = false;
    try {
        ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(data.data()),
                                                  static_cast<unsigned int>(data.size()), base)
                    : loader.LoadASCIIFromString(&model, &err, &warn, data.data(),
                                                 static_cast<unsigned int>(data.size()), base);
    } catch (const std::bad_alloc&) {
        throw;
    } catch (const std::exception& e) {
        throw InputError(name, std::string("invalid glTF: ") + clean_message(e.what()));
    }
    if (!ok) {
        std::string msg = clean_message(err);
        if (!ctx.allowed && msg.find("ile not found") != std::string::npos)
            msg += " (external files cannot be resolved for input given in memory)";
        throw InputError(name, "invalid glTF: " + msg);
    }
    // The input's bytes include its external buffers: a .gltf + .bin gets the budget its .glb would.
    const std::uint64_t budget =
        std::max<std::uint64_t>(std::uint64_t{256} << 20, 64 * (std::uint64_t(data.size()) + ctx.read_bytes));
    return SceneReader(model, name, budget).run();
}

} // namespace meshres
