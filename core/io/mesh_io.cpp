// Copyright meshres developers. MIT licence.
// Dispatch by extension, loading files into memory, and exact welding.
// We use our own parsers rather than Draco's: Draco's readers give no line
// numbers and trust header counts (allocating from them), which we must not.

#include "core/io/mesh_io.h"

#include "core/error.h"
#include "core/io/draco_io.h"
#include "core/io/gltf_io.h"
#include "core/io/readers.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace meshres {

namespace io_detail {

std::string quote(std::string_view s)
{
    constexpr std::size_t max_chars = 40;
    std::string out = "'";
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (i == max_chars) {
            out += "...";
            break;
        }
        const auto c = static_cast<unsigned char>(s[i]);
        if (c >= 0x20 && c < 0x7f && c != '\'' && c != '\\') {
            out += static_cast<char>(c);
        } else {
            static constexpr char hex[] = "0123456789abcdef";
            out += "\\x";
            out += hex[c >> 4];
            out += hex[c & 15];
        }
    }
    out += "'";
    return out;
}

} // namespace io_detail

namespace {

std::string lower_extension(const std::filesystem::path& path)
{
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c); });
    return ext;
}

std::string errno_text(int err) { return std::strerror(err); }

/// Closes a POSIX descriptor on scope exit.
struct FdCloser
{
    int fd;
    ~FdCloser()
    {
        if (fd >= 0)
            ::close(fd);
    }
};

/// The whole file, after checking it is a regular file within the size limit.
std::string load_file(const std::filesystem::path& path, const ReadOptions& options)
{
    const std::string name = path.string();
    // stat before open: opening a FIFO would block, and /dev/zero is endless.
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        throw InputError(name, "cannot open: " + errno_text(errno));
    if (S_ISDIR(st.st_mode))
        throw InputError(name, "is a directory, not a mesh file");
    if (!S_ISREG(st.st_mode))
        throw InputError(name, "is not a regular file");
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (size == 0)
        throw InputError(name, "file is empty");
    if (size > options.max_file_bytes)
        throw InputError(name, "file is " + std::to_string(size) + " bytes, more than the limit of " +
                                   std::to_string(options.max_file_bytes) + " (ReadOptions::max_file_bytes)");

    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        throw InputError(name, "cannot open: " + errno_text(errno));
    FdCloser closer{fd};

    std::string data(static_cast<std::size_t>(size), '\0');
    std::size_t got = 0;
    while (got < data.size()) {
        const ssize_t n = ::read(fd, data.data() + got, data.size() - got);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            throw InputError(name, "read failed: " + errno_text(errno));
        }
        if (n == 0)
            break; // the file shrank since stat; parse what is there
        got += static_cast<std::size_t>(n);
    }
    data.resize(got);
    if (data.empty())
        throw InputError(name, "file is empty");
    return data;
}

} // namespace

std::optional<MeshFormat> format_from_extension(const std::filesystem::path& path)
{
    const std::string ext = lower_extension(path);
    if (ext == ".obj")
        return MeshFormat::obj;
    if (ext == ".off")
        return MeshFormat::off;
    if (ext == ".ply")
        return MeshFormat::ply;
    if (ext == ".stl")
        return MeshFormat::stl;
    if (ext == ".gltf")
        return MeshFormat::gltf;
    if (ext == ".glb")
        return MeshFormat::glb;
    if (ext == ".drc")
        return MeshFormat::drc;
    return std::nullopt;
}

bool is_writable(MeshFormat format) { return format != MeshFormat::stl; }

namespace {

IndexedMesh parse(std::string_view data, MeshFormat format, const std::string& name,
                  const std::filesystem::path& base_dir, const ReadOptions& options)
{
    if (data.empty())
        throw InputError(name, "file is empty");
    IndexedMesh mesh;
    switch (format) {
    case MeshFormat::obj: mesh = io_detail::read_obj(data, name); break;
    case MeshFormat::off: mesh = io_detail::read_off(data, name); break;
    case MeshFormat::ply: mesh = io_detail::read_ply(data, name); break;
    case MeshFormat::stl: mesh = io_detail::read_stl(data, name); break; // welds itself
    case MeshFormat::gltf: mesh = read_gltf(data, false, name, base_dir, options); break;
    case MeshFormat::glb: mesh = read_gltf(data, true, name, base_dir, options); break;
    case MeshFormat::drc: mesh = decode_draco(data, name).mesh; break;
    }
    if (options.weld && format != MeshFormat::stl)
        weld_exact(mesh);
    return mesh;
}

constexpr const char* kExpected = "(expected .obj, .off, .ply, .stl, .gltf, .glb or .drc)";

} // namespace

IndexedMesh read_mesh_from_memory(std::string_view data, MeshFormat format, const std::string& name,
                                  const ReadOptions& options)
{
    return parse(data, format, name, {}, options);
}

IndexedMesh read_mesh(const std::filesystem::path& path, const ReadOptions& options)
{
    const std::string name = path.string();
    const auto format = format_from_extension(path);
    if (!format) {
        const std::string ext = path.extension().string();
        if (ext.empty())
            throw InputError(name, std::string("has no file extension ") + kExpected);
        throw InputError(name, "unknown mesh file extension " + io_detail::quote(ext) + " " + kExpected);
    }
    const std::string data = load_file(path, options);
    // External glTF buffers live next to the file.
    std::filesystem::path base = path.parent_path();
    if (base.empty())
        base = ".";
    return parse(data, *format, name, base, options);
}

void weld_exact(IndexedMesh& mesh)
{
    using Key = std::array<std::uint32_t, 3>;
    const std::size_t n = mesh.positions.size();
    if (n == 0)
        return;
    auto key_of = [](const Eigen::Vector3f& p) {
        Key k;
        for (int i = 0; i < 3; ++i) {
            // +0.0f normalises -0 so the two zeros weld.
            k[static_cast<std::size_t>(i)] = std::bit_cast<std::uint32_t>(p[i] + 0.0f);
        }
        return k;
    };
    auto hash_of = [](const Key& k) {
        std::uint64_t h = k[0] * 0x9E3779B97F4A7C15ull;
        h ^= (h >> 29) ^ (k[1] * 0xC2B2AE3D27D4EB4Full);
        h ^= (h >> 31) ^ (k[2] * 0x165667B19E3779F9ull);
        return h ^ (h >> 32);
    };

    // Open addressing: O(n) expected, and insertion order makes it deterministic.
    const std::size_t capacity = std::bit_ceil(std::max<std::size_t>(16, 2 * n));
    const std::size_t mask = capacity - 1;
    constexpr std::uint32_t empty = 0xFFFFFFFFu;
    std::vector<std::uint32_t> slots(capacity, empty);
    std::vector<Key> keys;
    keys.reserve(n);
    std::vector<std::uint32_t> remap(n);
    std::vector<Eigen::Vector3f> unique;
    unique.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Key k = key_of(mesh.positions[i]);
        std::size_t s = hash_of(k) & mask;
        while (slots[s] != empty && keys[slots[s]] != k)
            s = (s + 1) & mask;
        if (slots[s] == empty) {
            slots[s] = static_cast<std::uint32_t>(unique.size());
            keys.push_back(k);
            unique.push_back(mesh.positions[i]);
        }
        remap[i] = slots[s];
    }
    if (unique.size() == n)
        return;
    for (Triangle& t : mesh.triangles)
        for (auto& v : t)
            v = remap[v];
    mesh.positions = std::move(unique);
}

} // namespace meshres
