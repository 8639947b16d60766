// Copyright meshres developers. MIT licence.
// IndexedMesh <-> draco::Mesh through Draco's own encoder and decoder.

#include "core/io/draco_io.h"

#include "core/error.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace meshres {

namespace {

void check_options(const DracoOptions& o)
{
    if (o.position_bits < 1 || o.position_bits > 30)
        throw InvalidArgument("Draco position quantization must be 1..30 bits, not " +
                              std::to_string(o.position_bits));
    if (o.normal_bits < 1 || o.normal_bits > 30)
        throw InvalidArgument("Draco normal quantization must be 1..30 bits, not " + std::to_string(o.normal_bits));
    if (o.compression_level < 0 || o.compression_level > 10)
        throw InvalidArgument("Draco compression level must be 0..10, not " + std::to_string(o.compression_level));
}

/// Adds a float attribute with one value per point (identity mapping).
int add_float3(draco::Mesh& dm, draco::GeometryAttribute::Type type, std::span<const Eigen::Vector3f> values)
{
    draco::GeometryAttribute ga;
    ga.Init(type, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
    const int id = dm.AddAttribute(ga, true, static_cast<std::uint32_t>(values.size()));
    draco::PointAttribute* pa = dm.attribute(id);
    for (std::size_t i = 0; i < values.size(); ++i) {
        const std::array<float, 3> v{values[i].x(), values[i].y(), values[i].z()};
        pa->SetAttributeValue(draco::AttributeValueIndex(static_cast<std::uint32_t>(i)), v.data());
    }
    pa->set_unique_id(static_cast<std::uint32_t>(id));
    return id;
}

/// Adds an int16 attribute with one value per point (identity mapping).
int add_int16x3(draco::Mesh& dm, draco::GeometryAttribute::Type type, std::span<const std::array<std::int16_t, 3>> values)
{
    draco::GeometryAttribute ga;
    ga.Init(type, nullptr, 3, draco::DT_INT16, false, sizeof(std::int16_t) * 3, 0);
    const int id = dm.AddAttribute(ga, true, static_cast<std::uint32_t>(values.size()));
    draco::PointAttribute* pa = dm.attribute(id);
    for (std::size_t i = 0; i < values.size(); ++i)
        pa->SetAttributeValue(draco::AttributeValueIndex(static_cast<std::uint32_t>(i)), values[i].data());
    pa->set_unique_id(static_cast<std::uint32_t>(id));
    return id;
}

void set_faces(draco::Mesh& dm, std::span<const Triangle> triangles, std::size_t n, const char* who)
{
    dm.SetNumFaces(triangles.size());
    for (std::size_t f = 0; f < triangles.size(); ++f) {
        draco::Mesh::Face face;
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = triangles[f][static_cast<std::size_t>(k)];
            if (v >= n)
                throw InvalidArgument(std::string(who) + ": triangle " + std::to_string(f) + " references vertex " +
                                      std::to_string(v) + " but the mesh has " + std::to_string(n) + " vertices");
            face[k] = draco::PointIndex(v);
        }
        dm.SetFace(draco::FaceIndex(static_cast<std::uint32_t>(f)), face);
    }
}

std::string run_encoder(draco::Encoder& encoder, const draco::Mesh& dm)
{
    draco::EncoderBuffer buffer;
    const draco::Status status = encoder.EncodeMeshToBuffer(dm, &buffer);
    if (!status.ok())
        throw OutputError(std::string("Draco encoder failed: ") + status.error_msg());
    return std::string(buffer.data(), buffer.size());
}

} // namespace

DracoEncoded encode_draco_int16(std::span<const std::array<std::int16_t, 3>> positions,
                                std::span<const std::array<std::int16_t, 3>> normals,
                                std::span<const Triangle> triangles, int compression_level)
{
    if (compression_level < 0 || compression_level > 10)
        throw InvalidArgument("Draco compression level must be 0..10, not " + std::to_string(compression_level));
    if (triangles.empty())
        throw InvalidArgument("encode_draco_int16: no triangles");
    if (!normals.empty() && normals.size() != positions.size())
        throw InvalidArgument("encode_draco_int16: normals must be one per position");
    if (positions.size() > std::numeric_limits<std::int32_t>::max())
        throw InvalidArgument("encode_draco_int16: too many vertices for Draco");
    draco::Mesh dm;
    dm.set_num_points(static_cast<std::uint32_t>(positions.size()));
    DracoEncoded out;
    out.position_id = add_int16x3(dm, draco::GeometryAttribute::POSITION, positions);
    if (!normals.empty())
        out.normal_id = add_int16x3(dm, draco::GeometryAttribute::GENERIC, normals);
    set_faces(dm, triangles, positions.size(), "encode_draco_int16");
    draco::Encoder encoder;
    const int speed = 10 - compression_level;
    encoder.SetSpeedOptions(speed, speed);
    out.bytes = run_encoder(encoder, dm);
    return out;
}

DracoEncoded encode_draco(const IndexedMesh& mesh, std::span<const Eigen::Vector3f> normals, const DracoOptions& options)
{
    check_options(options);
    const std::size_t n = mesh.n_vertices();
    if (mesh.triangles.empty())
        throw InvalidArgument("encode_draco: the mesh has no triangles");
    if (n > std::numeric_limits<std::int32_t>::max())
        throw InvalidArgument("encode_draco: too many vertices for Draco");
    if (!normals.empty() && normals.size() != n)
        throw InvalidArgument("encode_draco: " + std::to_string(normals.size()) + " normals for " + std::to_string(n) +
                              " vertices");
    for (std::size_t i = 0; i < n; ++i)
        if (!mesh.positions[i].allFinite())
            throw InvalidArgument("encode_draco: vertex " + std::to_string(i) + " has a non-finite position");

    draco::Mesh dm;
    dm.set_num_points(static_cast<std::uint32_t>(n));
    DracoEncoded out;
    out.position_id = add_float3(dm, draco::GeometryAttribute::POSITION, mesh.positions);
    if (!normals.empty())
        out.normal_id = add_float3(dm, draco::GeometryAttribute::NORMAL, normals);
    set_faces(dm, mesh.triangles, n, "encode_draco");

    draco::Encoder encoder;
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, options.position_bits);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, options.normal_bits);
    const int speed = 10 - options.compression_level;
    encoder.SetSpeedOptions(speed, speed);
    out.bytes = run_encoder(encoder, dm);
    return out;
}

double draco_quantization_step(const IndexedMesh& mesh, int bits)
{
    if (bits < 1 || bits > 30)
        throw InvalidArgument("draco_quantization_step: bits must be 1..30");
    if (mesh.positions.empty())
        return 0;
    const auto [lo, hi] = position_bounds(mesh.positions);
    const double extent = (hi - lo).cast<double>().maxCoeff();
    return extent / double((std::uint64_t{1} << bits) - 1);
}

namespace {

// Draco's decoder sizes its tables by the counts in the connectivity header
// before it has read the data they describe, so a few crafted bytes can make
// it allocate gigabytes (a fuzzer found a 78-byte file that does). The header
// is read here first (bitstream 2.x, as Draco's specification lays it out:
// ParseHeader, DecodeMetadata, DecodeConnectivityData) and counts out of
// proportion to the file are refused. For scale: Edgebreaker and rANS code a
// flat grid of 977,202 triangles at 14 bits in 167,142 bytes (6 per byte),
// and with 1-bit positions, which collapse it, in 1,769 bytes (552 per byte).
constexpr std::uint64_t kMaxTrianglesPerByte = 1024;

class DracoHeaderReader
{
public:
    DracoHeaderReader(std::string_view bytes, const std::string& name) : b_(bytes), name_(name) {}
    std::uint8_t u8()
    {
        if (at_ >= b_.size())
            truncated();
        return std::uint8_t(b_[at_++]);
    }
    std::uint64_t varint() // Draco's varUI32 and varUI64
    {
        std::uint64_t v = 0;
        for (unsigned shift = 0; shift < 64; shift += 7) {
            const std::uint8_t byte = u8();
            v |= std::uint64_t(byte & 0x7f) << shift;
            if (!(byte & 0x80))
                return v;
        }
        throw InputError(name_, "invalid Draco data: a count of more than 64 bits");
    }
    void skip(std::size_t n)
    {
        if (n > b_.size() - at_)
            truncated();
        at_ += n;
    }
    // One metadata element: its (key, value) entries, then its nested
    // elements. Every entry takes bytes, so a huge count runs out of them.
    void skip_metadata_element(int depth)
    {
        if (depth > 32)
            throw InputError(name_, "invalid Draco data: metadata nested more than 32 deep");
        for (std::uint64_t n = varint(), i = 0; i < n; ++i) {
            skip(u8());
            skip(u8());
        }
        for (std::uint64_t n = varint(), i = 0; i < n; ++i) {
            skip(u8());
            skip_metadata_element(depth + 1);
        }
    }

private:
    [[noreturn]] void truncated() const { throw InputError(name_, "invalid Draco data: truncated header"); }
    std::string_view b_;
    const std::string& name_;
    std::size_t at_ = 0;
};

// Refuses mesh bitstreams other than 2.0-2.2 and, before Draco allocates, a
// mesh header whose triangle or vertex count the file could not plausibly hold.
void check_draco_header(std::string_view bytes, const std::string& name)
{
    DracoHeaderReader r(bytes, name);
    r.skip(5); // "DRACO", checked by the caller
    const unsigned major = r.u8(), minor = r.u8();
    const unsigned type = r.u8(), method = r.u8();
    const unsigned flags = r.u8() | (unsigned(r.u8()) << 8);
    if (type != 1) // not TRIANGULAR_MESH: the caller says what it is
        return;
    if (major != 2 || minor > 2) // meshes: Draco 1.5 writes 2.2
        throw InputError(name, "Draco bitstream version " + std::to_string(major) + "." + std::to_string(minor) +
                                   " is not supported for meshes (2.0 to 2.2 are)");
    if (flags & 0x8000) { // METADATA_FLAG_MASK
        for (std::uint64_t n = r.varint(), i = 0; i < n; ++i) {
            r.varint(); // attribute id
            r.skip_metadata_element(0);
        }
        r.skip_metadata_element(0); // the file's
    }
    std::uint64_t triangles = 0, vertices = 0;
    if (method == 0) { // MESH_SEQUENTIAL_ENCODING
        triangles = r.varint();
        vertices = r.varint();
    } else if (method == 1) { // MESH_EDGEBREAKER_ENCODING
        r.u8();               // traversal decoder type
        if (minor < 2)
            vertices = r.varint(); // new vertices (2.0 and 2.1 only)
        vertices += r.varint();    // encoded vertices
        triangles = r.varint();
    } else
        throw InputError(name, "invalid Draco data: unknown encoder method " + std::to_string(method));
    const std::uint64_t most = kMaxTrianglesPerByte * bytes.size();
    if (triangles > most || vertices > 3 * most)
        throw InputError(name, "the Draco header claims " + std::to_string(triangles) + " triangles and " +
                                   std::to_string(vertices) + " vertices in " + std::to_string(bytes.size()) +
                                   " bytes, more than " + std::to_string(kMaxTrianglesPerByte) +
                                   " triangles per byte: refused before decoding");
}

} // namespace

DracoDecoded decode_draco(std::string_view bytes, const std::string& name, int position_unique_id,
                          int normal_unique_id)
{
    // Draco's header is the 5 bytes "DRACO", then versions, encoder type and
    // method; refuse anything else before handing bytes to the decoder.
    if (bytes.size() < 5 || bytes.substr(0, 5) != "DRACO")
        throw InputError(name, "not a Draco file (no 'DRACO' signature)");
    draco::DecoderBuffer buffer;
    buffer.Init(bytes.data(), bytes.size());
    auto type = draco::Decoder::GetEncodedGeometryType(&buffer);
    if (!type.ok())
        throw InputError(name, std::string("invalid Draco data: ") + type.status().error_msg());
    if (type.value() != draco::TRIANGULAR_MESH)
        throw InputError(name, "the Draco data is a point cloud, not a triangle mesh");
    check_draco_header(bytes, name);
    buffer.Init(bytes.data(), bytes.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok())
        throw InputError(name, std::string("cannot decode the Draco mesh: ") + decoded.status().error_msg());
    const std::unique_ptr<draco::Mesh> dm = std::move(decoded).value();
    if (!dm)
        throw InputError(name, "cannot decode the Draco mesh");

    auto find = [&](int unique_id, draco::GeometryAttribute::Type type) -> const draco::PointAttribute* {
        if (unique_id >= 0)
            return dm->GetAttributeByUniqueId(static_cast<std::uint32_t>(unique_id));
        return dm->GetNamedAttribute(type);
    };
    const draco::PointAttribute* pos = find(position_unique_id, draco::GeometryAttribute::POSITION);
    if (!pos)
        throw InputError(name, position_unique_id >= 0
                                   ? "the Draco mesh has no attribute with unique id " +
                                         std::to_string(position_unique_id) + " for POSITION"
                                   : std::string("the Draco mesh has no POSITION attribute"));
    if (pos->num_components() < 3)
        throw InputError(name, "the Draco POSITION attribute has fewer than 3 components");
    const std::uint32_t n = dm->num_points();
    if (dm->num_faces() == 0)
        throw InputError(name, "no triangles");

    DracoDecoded out;
    out.mesh.positions.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) {
        std::array<float, 3> v{};
        const draco::AttributeValueIndex avi = pos->mapped_index(draco::PointIndex(i));
        if (avi.value() >= pos->size() || !pos->ConvertValue<float, 3>(avi, v.data()))
            throw InputError(name, "cannot read Draco position " + std::to_string(i));
        if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
            throw InputError(name, "Draco position " + std::to_string(i) + " is not finite");
        out.mesh.positions[i] = Eigen::Vector3f(v[0], v[1], v[2]);
    }
    if (const draco::PointAttribute* nrm = find(normal_unique_id, draco::GeometryAttribute::NORMAL);
        nrm && nrm->num_components() >= 3 && (normal_unique_id >= 0 || position_unique_id < 0)) {
        out.normals.resize(n);
        for (std::uint32_t i = 0; i < n; ++i) {
            std::array<float, 3> v{};
            const draco::AttributeValueIndex avi = nrm->mapped_index(draco::PointIndex(i));
            if (avi.value() >= nrm->size() || !nrm->ConvertValue<float, 3>(avi, v.data()))
                throw InputError(name, "cannot read Draco normal " + std::to_string(i));
            if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
                throw InputError(name, "Draco normal " + std::to_string(i) + " is not finite");
            out.normals[i] = Eigen::Vector3f(v[0], v[1], v[2]);
        }
    }
    out.mesh.triangles.resize(dm->num_faces());
    for (std::uint32_t f = 0; f < dm->num_faces(); ++f) {
        const draco::Mesh::Face& face = dm->face(draco::FaceIndex(f));
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = face[k].value();
            if (v >= n)
                throw InputError(name, "Draco face " + std::to_string(f) + " references point " + std::to_string(v) +
                                           " but there are " + std::to_string(n));
            out.mesh.triangles[f][static_cast<std::size_t>(k)] = v;
        }
    }
    return out;
}

} // namespace meshres
