// Copyright meshres developers. MIT licence.
// PLY (ascii, binary_little_endian, binary_big_endian). Reads x/y/z of the
// `vertex` element (any numeric type) and the `vertex_indices` (or
// `vertex_index`) list of the `face` element; every other element and
// property is skipped by its declared type.

#include "core/io/readers.h"

#include <algorithm>
#include <cstdio>
#include <vector>

namespace meshres::io_detail {

namespace {

enum class Type { i8, u8, i16, u16, i32, u32, f32, f64 };
enum class Encoding { ascii, little, big };
enum class Role { skip, x, y, z, indices };

std::size_t size_of(Type t)
{
    switch (t) {
    case Type::i8:
    case Type::u8: return 1;
    case Type::i16:
    case Type::u16: return 2;
    case Type::i32:
    case Type::u32:
    case Type::f32: return 4;
    case Type::f64: return 8;
    }
    return 0;
}

bool is_integer(Type t) { return t != Type::f32 && t != Type::f64; }

bool parse_type(std::string_view s, Type& t)
{
    struct Name
    {
        std::string_view name;
        Type type;
    };
    static constexpr Name names[] = {
        {"char", Type::i8},    {"int8", Type::i8},     {"uchar", Type::u8},   {"uint8", Type::u8},
        {"short", Type::i16},  {"int16", Type::i16},   {"ushort", Type::u16}, {"uint16", Type::u16},
        {"int", Type::i32},    {"int32", Type::i32},   {"uint", Type::u32},   {"uint32", Type::u32},
        {"float", Type::f32},  {"float32", Type::f32}, {"double", Type::f64}, {"float64", Type::f64},
    };
    for (const Name& n : names)
        if (n.name == s) {
            t = n.type;
            return true;
        }
    return false;
}

struct Property
{
    std::string name;
    Type type = Type::f32;
    bool is_list = false;
    Type count_type = Type::u8;
    Role role = Role::skip;
};

struct Element
{
    std::string name;
    std::uint64_t count = 0;
    long line = 0;
    std::vector<Property> props;
};

struct Header
{
    Encoding encoding = Encoding::ascii;
    std::vector<Element> elements;
    std::size_t body_offset = 0;
    long body_line = 0;
    const Element* vertex = nullptr;
    const Element* face = nullptr;
};

Header parse_header(std::string_view data, const std::string& name)
{
    Header h;
    bool have_format = false;
    std::size_t pos = 0;
    long line = 0;
    for (;;) {
        if (pos >= data.size())
            throw InputError(name, "header has no end_header line (truncated or not a PLY file)", line);
        std::size_t nl = data.find('\n', pos);
        const bool last = nl == std::string_view::npos;
        std::string_view text = data.substr(pos, last ? std::string_view::npos : nl - pos);
        pos = last ? data.size() : nl + 1;
        ++line;
        if (!text.empty() && text.back() == '\r')
            text.remove_suffix(1);

        if (line == 1) {
            if (text != "ply")
                throw InputError(name, "not a PLY file (first line must be 'ply')", 1);
            continue;
        }
        TextScanner words(text, /*hash_comments=*/false, line);
        std::string_view key;
        if (!words.token_on_line(key))
            continue; // tolerate blank header lines
        if (key == "comment" || key == "obj_info")
            continue;
        std::string_view a, b, c, d;
        if (key == "end_header") {
            if (!have_format)
                throw InputError(name, "header has no format line", line);
            if (last)
                throw InputError(name, "no data after end_header", line);
            h.body_offset = pos;
            h.body_line = line + 1;
            break;
        }
        if (key == "format") {
            if (!words.token_on_line(a))
                throw InputError(name, "format line needs an encoding", line);
            if (a == "ascii")
                h.encoding = Encoding::ascii;
            else if (a == "binary_little_endian")
                h.encoding = Encoding::little;
            else if (a == "binary_big_endian")
                h.encoding = Encoding::big;
            else
                throw InputError(name, "unknown PLY format " + quote(a), line);
            have_format = true;
        } else if (key == "element") {
            Element e;
            if (!words.token_on_line(a) || !words.token_on_line(b))
                throw InputError(name, "element line needs a name and a count", line);
            if (!parse_int(b, e.count))
                throw InputError(name, "invalid element count " + quote(b), line);
            e.name = std::string(a);
            e.line = line;
            for (const Element& other : h.elements)
                if (other.name == e.name)
                    throw InputError(name, "duplicate element " + quote(a), line);
            h.elements.push_back(std::move(e));
        } else if (key == "property") {
            if (h.elements.empty())
                throw InputError(name, "property before any element", line);
            Property p;
            if (!words.token_on_line(a))
                throw InputError(name, "property line needs a type", line);
            if (a == "list") {
                if (!words.token_on_line(b) || !words.token_on_line(c) || !words.token_on_line(d))
                    throw InputError(name, "list property needs a count type, an item type and a name", line);
                if (!parse_type(b, p.count_type) || !is_integer(p.count_type))
                    throw InputError(name, "invalid list count type " + quote(b), line);
                if (!parse_type(c, p.type))
                    throw InputError(name, "unknown property type " + quote(c), line);
                p.is_list = true;
                p.name = std::string(d);
            } else {
                if (!parse_type(a, p.type))
                    throw InputError(name, "unknown property type " + quote(a), line);
                if (!words.token_on_line(b))
                    throw InputError(name, "property line needs a name", line);
                p.name = std::string(b);
            }
            h.elements.back().props.push_back(std::move(p));
        } else {
            throw InputError(name, "unexpected header line " + quote(text), line);
        }
    }

    for (Element& e : h.elements) {
        if (e.name == "vertex") {
            int found = 0;
            for (Property& p : e.props) {
                const Role r = p.name == "x" ? Role::x : p.name == "y" ? Role::y : p.name == "z" ? Role::z : Role::skip;
                if (r == Role::skip)
                    continue;
                if (p.is_list)
                    throw InputError(name, "vertex property " + quote(p.name) + " is a list", e.line);
                p.role = r;
                ++found;
            }
            if (found != 3)
                throw InputError(name, "vertex element needs exactly one each of x, y and z", e.line);
            h.vertex = &e;
        } else if (e.name == "face") {
            for (Property& p : e.props) {
                if ((p.name == "vertex_indices" || p.name == "vertex_index") && h.face == nullptr) {
                    if (!p.is_list || !is_integer(p.type))
                        throw InputError(name, quote(p.name) + " must be a list of integers", e.line);
                    p.role = Role::indices;
                    h.face = &e;
                }
            }
            if (!h.face)
                throw InputError(name, "face element has no vertex_indices list", e.line);
        }
    }
    if (!h.vertex)
        throw InputError(name, "no vertex element");
    if (!h.face || h.face->count == 0)
        throw InputError(name, "no triangles (no face element, or 0 faces)");
    if (h.vertex->count == 0)
        throw InputError(name, "no vertices (vertex element count is 0)");
    if (h.vertex->count > 0xFFFFFFFFull)
        throw InputError(name, "too many vertices", h.vertex->line);
    return h;
}

/// Collects the mesh while elements are decoded, validating as it goes.
struct Sink
{
    const std::string& name;
    std::uint64_t n_vertices;
    IndexedMesh mesh;
    Eigen::Vector3f p = Eigen::Vector3f::Zero();
    std::uint32_t first = 0, prev = 0;

    /// Ascii errors carry the line; binary ones name the record instead.
    [[noreturn]] void fail(const std::string& what, std::uint64_t record, const char* element, long line) const
    {
        if (line > 0)
            throw InputError(name, what, line);
        throw InputError(name, std::string(element) + " " + std::to_string(record) + ": " + what);
    }

    void face_index(std::int64_t v, std::uint64_t k, std::uint64_t record, long line)
    {
        if (v < 0 || static_cast<std::uint64_t>(v) >= n_vertices)
            fail("vertex index " + std::to_string(v) + " out of range (mesh has " + std::to_string(n_vertices) +
                     " vertices)",
                 record, "face", line);
        const auto u = static_cast<std::uint32_t>(v);
        if (k == 0)
            first = u;
        else if (k >= 2)
            mesh.triangles.push_back({first, prev, u}); // fan triangulation
        prev = u;
    }

    void face_count(std::uint64_t n, std::uint64_t record, long line) const
    {
        if (n < 3)
            fail("face with " + std::to_string(n) + " vertices (at least 3 needed)", record, "face", line);
        if (n > n_vertices)
            fail("face with " + std::to_string(n) + " vertices, more than the mesh's " + std::to_string(n_vertices),
                 record, "face", line);
    }
};

// ---- binary -----------------------------------------------------------------

template <class T>
T load(const char* p, bool swap)
{
    if constexpr (sizeof(T) == 1) {
        (void)swap;
        T v;
        std::memcpy(&v, p, 1);
        return v;
    } else {
        using U = std::conditional_t<sizeof(T) == 2, std::uint16_t,
                                     std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>;
        U u;
        std::memcpy(&u, p, sizeof(U));
        if (swap) {
            if constexpr (sizeof(T) == 2)
                u = static_cast<U>(__builtin_bswap16(u));
            else if constexpr (sizeof(T) == 4)
                u = __builtin_bswap32(u);
            else
                u = __builtin_bswap64(u);
        }
        return std::bit_cast<T>(u);
    }
}

double load_double(Type t, const char* p, bool swap)
{
    switch (t) {
    case Type::i8: return load<std::int8_t>(p, swap);
    case Type::u8: return load<std::uint8_t>(p, swap);
    case Type::i16: return load<std::int16_t>(p, swap);
    case Type::u16: return load<std::uint16_t>(p, swap);
    case Type::i32: return load<std::int32_t>(p, swap);
    case Type::u32: return load<std::uint32_t>(p, swap);
    case Type::f32: return load<float>(p, swap);
    case Type::f64: return load<double>(p, swap);
    }
    return 0;
}

std::int64_t load_int(Type t, const char* p, bool swap)
{
    switch (t) {
    case Type::i8: return load<std::int8_t>(p, swap);
    case Type::u8: return load<std::uint8_t>(p, swap);
    case Type::i16: return load<std::int16_t>(p, swap);
    case Type::u16: return load<std::uint16_t>(p, swap);
    case Type::i32: return load<std::int32_t>(p, swap);
    case Type::u32: return load<std::uint32_t>(p, swap);
    case Type::f32:
    case Type::f64: break; // rejected by the header parser
    }
    return 0;
}

float to_coordinate(Type t, const char* p, bool swap, Sink& sink, std::uint64_t record)
{
    if (t == Type::f32) {
        const float f = load<float>(p, swap);
        if (!std::isfinite(f))
            sink.fail("non-finite coordinate", record, "vertex", 0);
        return f;
    }
    const double d = load_double(t, p, swap);
    if (!std::isfinite(d))
        sink.fail("non-finite coordinate", record, "vertex", 0);
    if (std::abs(d) > std::numeric_limits<float>::max())
    {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%g", d);
        sink.fail(std::string("coordinate ") + buf + " is out of float range", record, "vertex", 0);
    }
    return static_cast<float>(d);
}

void read_binary(std::string_view body, const Header& h, Sink& sink)
{
    const bool swap = (h.encoding == Encoding::big) != (std::endian::native == std::endian::big);
    const char* p = body.data();
    const char* const end = body.data() + body.size();
    for (const Element& e : h.elements) {
        std::size_t min_size = 0;
        for (const Property& prop : e.props) {
            if (!prop.is_list)
                min_size += size_of(prop.type);
            else // a face list holds at least 3 indices
                min_size += size_of(prop.count_type) + (prop.role == Role::indices ? 3 * size_of(prop.type) : 0);
        }
        const auto left = static_cast<std::uint64_t>(end - p);
        if (e.count > 0 && min_size == 0)
            throw InputError(sink.name, "element " + quote(e.name) + " has no properties", e.line);
        // The untrusted count must fit in the bytes present before anything is reserved.
        if (e.count > left / std::max<std::size_t>(min_size, 1))
            throw InputError(sink.name, "header claims " + std::to_string(e.count) + " " + quote(e.name) +
                                            " elements (at least " + std::to_string(min_size) +
                                            " bytes each) but only " + std::to_string(left) +
                                            " bytes remain (truncated file?)",
                             e.line);
        const bool is_vertex = &e == h.vertex, is_face = &e == h.face;
        if (is_vertex)
            sink.mesh.positions.reserve(e.count);
        if (is_face)
            sink.mesh.triangles.reserve(e.count);
        for (std::uint64_t r = 0; r < e.count; ++r) {
            for (const Property& prop : e.props) {
                if (!prop.is_list) {
                    const std::size_t s = size_of(prop.type);
                    if (static_cast<std::size_t>(end - p) < s)
                        throw InputError(sink.name, "unexpected end of file in " + quote(e.name) + " " +
                                                        std::to_string(r) + " (truncated file?)");
                    if (prop.role != Role::skip)
                        sink.p[static_cast<int>(prop.role) - static_cast<int>(Role::x)] =
                            to_coordinate(prop.type, p, swap, sink, r);
                    p += s;
                    continue;
                }
                const std::size_t cs = size_of(prop.count_type), is = size_of(prop.type);
                if (static_cast<std::size_t>(end - p) < cs)
                    throw InputError(sink.name, "unexpected end of file in " + quote(e.name) + " " + std::to_string(r) +
                                                    " (truncated file?)");
                const std::int64_t n = load_int(prop.count_type, p, swap);
                p += cs;
                if (n < 0)
                    sink.fail("negative list length " + std::to_string(n), r, e.name.c_str(), 0);
                const auto un = static_cast<std::uint64_t>(n);
                if (prop.role == Role::indices)
                    sink.face_count(un, r, 0);
                if (un > static_cast<std::uint64_t>(end - p) / is)
                    throw InputError(sink.name, "unexpected end of file in " + quote(e.name) + " " + std::to_string(r) +
                                                    ": list of " + std::to_string(un) + " items (truncated file?)");
                if (prop.role == Role::indices)
                    for (std::uint64_t k = 0; k < un; ++k)
                        sink.face_index(load_int(prop.type, p + k * is, swap), k, r, 0);
                p += un * is;
            }
            if (is_vertex)
                sink.mesh.positions.push_back(sink.p);
        }
    }
}

// ---- ascii ------------------------------------------------------------------

void read_ascii(std::string_view body, const Header& h, Sink& sink)
{
    TextScanner scan(body, /*hash_comments=*/false, h.body_line);
    std::string_view tok;
    auto next = [&](const Element& e, std::uint64_t r) {
        if (!scan.token(tok))
            throw InputError(sink.name, "unexpected end of file in " + quote(e.name) + " " + std::to_string(r) +
                                            " of " + std::to_string(e.count) + " (truncated file?)",
                             scan.line());
    };
    auto integer = [&]() {
        std::int64_t v = 0;
        if (!parse_int(tok, v))
            throw InputError(sink.name, "invalid integer " + quote(tok), scan.line());
        return v;
    };
    auto skip_number = [&](Type t) {
        if (is_integer(t)) {
            (void)integer();
            return;
        }
        double d = 0;
        auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), d);
        if (ptr != tok.data() + tok.size() || (ec != std::errc() && ec != std::errc::result_out_of_range))
            throw InputError(sink.name, "invalid number " + quote(tok), scan.line());
    };

    for (const Element& e : h.elements) {
        if (e.count > 0 && e.props.empty())
            throw InputError(sink.name, "element " + quote(e.name) + " has no properties", e.line);
        // Every value takes at least 2 bytes (a digit and a separator); a face
        // list at least 4 values.
        std::uint64_t min_values = 0;
        for (const Property& prop : e.props)
            min_values += prop.role == Role::indices ? 4 : 1;
        const std::uint64_t left = scan.remaining() + 1;
        if (e.count > left / (2 * min_values))
            throw InputError(sink.name, "header claims " + std::to_string(e.count) + " " + quote(e.name) +
                                            " elements but only " + std::to_string(scan.remaining()) +
                                            " bytes remain (truncated file?)",
                             e.line);
        const bool is_vertex = &e == h.vertex, is_face = &e == h.face;
        if (is_vertex)
            sink.mesh.positions.reserve(e.count);
        if (is_face)
            sink.mesh.triangles.reserve(e.count);
        for (std::uint64_t r = 0; r < e.count; ++r) {
            for (const Property& prop : e.props) {
                next(e, r);
                if (!prop.is_list) {
                    if (prop.role != Role::skip)
                        sink.p[static_cast<int>(prop.role) - static_cast<int>(Role::x)] =
                            parse_coordinate(tok, sink.name, scan.line());
                    else
                        skip_number(prop.type);
                    continue;
                }
                const std::int64_t n = integer();
                if (n < 0)
                    throw InputError(sink.name, "negative list length " + std::to_string(n), scan.line());
                const auto un = static_cast<std::uint64_t>(n);
                if (prop.role == Role::indices)
                    sink.face_count(un, r, scan.line());
                // A huge count simply runs out of tokens: nothing is sized by it.
                for (std::uint64_t k = 0; k < un; ++k) {
                    next(e, r);
                    if (prop.role == Role::indices)
                        sink.face_index(integer(), k, r, scan.line());
                    else
                        skip_number(prop.type);
                }
            }
            if (is_vertex)
                sink.mesh.positions.push_back(sink.p);
        }
    }
}

} // namespace

IndexedMesh read_ply(std::string_view data, const std::string& name)
{
    const Header h = parse_header(data, name);
    Sink sink{name, h.vertex->count, {}};
    const std::string_view body = data.substr(h.body_offset);
    if (h.encoding == Encoding::ascii)
        read_ascii(body, h, sink);
    else
        read_binary(body, h, sink);
    require_triangles(sink.mesh, name);
    return std::move(sink.mesh);
}

} // namespace meshres::io_detail
