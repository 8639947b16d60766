// Copyright meshres developers. MIT licence.
// Incremental stream reader. Every count is checked against the bytes that
// hold it before anything is allocated, every header and payload against
// its checksum before it is used; the first problem ends decoding at the
// last good state.

#include "core/error.h"
#include "stream/format.h"
#include "stream/stream.h"

#include <xxhash.h>
#include <zstd.h>

#include <cstring>
#include <fstream>

namespace meshres::stream {

namespace {

template <class T>
T get(const std::uint8_t* p)
{
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
}

struct Cursor
{
    const std::uint8_t* p;
    const std::uint8_t* end;
    bool ok = true;
    std::uint64_t varint()
    {
        std::uint64_t v = 0;
        for (int shift = 0; shift < 64; shift += 7)
        {
            if (p >= end)
                return ok = false, 0;
            const std::uint8_t b = *p++;
            v |= std::uint64_t(b & 0x7f) << shift;
            if (!(b & 0x80))
                return v;
        }
        return ok = false, 0;
    }
    std::uint8_t u8()
    {
        if (p >= end)
            return ok = false, 0;
        return *p++;
    }
    Eigen::Vector3f pos_xor(const Eigen::Vector3f& predictor)
    {
        if (end - p < 12)
            return ok = false, Eigen::Vector3f::Zero();
        Eigen::Vector3f v;
        for (int i = 0; i < 3; ++i)
        {
            std::uint32_t x, b;
            std::memcpy(&x, p + 4 * i, 4);
            std::memcpy(&b, &predictor[i], 4);
            x ^= b;
            std::memcpy(&v[i], &x, 4);
        }
        p += 12;
        if (!v.allFinite())
            ok = false;
        return v;
    }
    Eigen::Vector3f pos()
    {
        if (end - p < 12)
            return ok = false, Eigen::Vector3f::Zero();
        Eigen::Vector3f v;
        std::memcpy(v.data(), p, 12);
        p += 12;
        if (!v.allFinite())
            ok = false;
        return v;
    }
};

} // namespace

Decoder::Decoder(std::uint16_t stop_at_level, std::string name) : name_(std::move(name)), stop_level_(stop_at_level) {}

std::size_t Decoder::feed(const void* data, std::size_t size)
{
    if (stopped())
        return 0;
    buffer_.insert(buffer_.end(), static_cast<const std::uint8_t*>(data), static_cast<const std::uint8_t*>(data) + size);
    std::size_t applied = 0;
    if (!header_read_)
    {
        if (buffer_.size() < kFileHeaderSize)
            return 0;
        const std::uint8_t* h = buffer_.data();
        if (std::memcmp(h, kFileMagic, 4) != 0)
            return error_ = "not a meshres stream (bad magic)", 0;
        if (get<std::uint64_t>(h + 48) != XXH64(h, 48, 0))
            return error_ = "file header checksum mismatch", 0;
        const std::uint16_t version = get<std::uint16_t>(h + 4);
        if (version > kVersion)
            return error_ = "stream version " + std::to_string(version) + " is newer than this reader (" +
                            std::to_string(kVersion) + ")",
                   0;
        if (get<std::uint16_t>(h + 6) != 0)
            return error_ = "unsupported stream flags", 0;
        level_count_ = get<std::uint32_t>(h + 8);
        block_count_ = get<std::uint32_t>(h + 12);
        record_count_ = get<std::uint64_t>(h + 16);
        header_read_ = true;
        consumed_ = kFileHeaderSize;
    }
    while (!stopped() && blocks_.size() < block_count_)
    {
        if (buffer_.size() - consumed_ < kBlockHeaderSize)
            break;
        const std::uint8_t* bh = buffer_.data() + consumed_;
        if (std::memcmp(bh, kBlockMagic, 4) != 0)
        {
            error_ = "block " + std::to_string(blocks_.size()) + ": bad magic";
            break;
        }
        const std::uint32_t csize = get<std::uint32_t>(bh + 8);
        if (buffer_.size() - consumed_ - kBlockHeaderSize < csize)
            break; // wait for the rest of the block
        if (!decode_block(bh, bh + kBlockHeaderSize))
            break;
        consumed_ += kBlockHeaderSize + csize;
        ++applied;
        if (blocks_.back().ends_level && blocks_.back().level == stop_level_)
            stopped_ = true;
    }
    // Keep memory bounded by what is still undecoded.
    if (consumed_ > (1u << 20) && consumed_ == buffer_.size())
    {
        buffer_.clear();
        buffer_.shrink_to_fit();
        offset_base_ += consumed_;
        consumed_ = 0;
    }
    return applied;
}

void Decoder::finish()
{
    if (!error_.empty() || stopped_ || complete())
        return;
    error_ = !header_read_ ? "truncated inside the file header"
                           : "truncated: " + std::to_string(blocks_.size()) + " of " + std::to_string(block_count_) +
                                 " blocks complete";
}

bool Decoder::decode_block(const std::uint8_t* bh, const std::uint8_t* payload)
{
    const std::string where = "block " + std::to_string(blocks_.size());
    const std::uint32_t csize = get<std::uint32_t>(bh + 8), usize = get<std::uint32_t>(bh + 12);
    XXH64_state_t* st = XXH64_createState();
    XXH64_reset(st, 0);
    XXH64_update(st, bh, 40);
    XXH64_update(st, payload, csize);
    const bool sum_ok = XXH64_digest(st) == get<std::uint64_t>(bh + 40);
    XXH64_freeState(st);
    if (!sum_ok)
        return error_ = where + ": checksum mismatch", false;
    BlockInfo info;
    info.offset = offset_base_ + consumed_;
    info.size = kBlockHeaderSize + csize;
    const auto kind = BlockKind(bh[4]);
    info.base = kind == BlockKind::base;
    info.ends_level = (bh[5] & kBlockEndsLevel) != 0;
    info.level = get<std::uint16_t>(bh + 6);
    const std::uint32_t items = get<std::uint32_t>(bh + 16), items2 = get<std::uint32_t>(bh + 20);
    info.vertices = get<std::uint32_t>(bh + 24);
    info.faces = get<std::uint32_t>(bh + 28);
    info.resolution = get<float>(bh + 32);
    info.error = get<float>(bh + 36);
    if ((blocks_.empty()) != info.base || (kind != BlockKind::base && kind != BlockKind::refinement))
        return error_ = where + ": unexpected block kind", false;
    if (usize > kMaxBlockBytes)
        return error_ = where + ": declares " + std::to_string(usize) + " bytes, more than the format allows", false;
    const unsigned long long frame = ZSTD_getFrameContentSize(payload, csize);
    if (frame == ZSTD_CONTENTSIZE_ERROR || frame != usize)
        return error_ = where + ": compressed frame does not match its declared size", false;
    std::string raw(usize, '\0');
    const std::size_t got = ZSTD_decompress(raw.data(), raw.size(), payload, csize);
    if (ZSTD_isError(got) || got != usize)
        return error_ = where + ": corrupt compressed payload", false;

    if (info.base)
    {
        if (std::uint64_t(items) * 12 + std::uint64_t(items2) * 12 != usize || items2 == 0)
            return error_ = where + ": base counts do not match its size", false;
        IndexedMesh base;
        base.positions.resize(items);
        std::memcpy(base.positions.data(), raw.data(), std::size_t(items) * 12);
        base.triangles.resize(items2);
        std::memcpy(base.triangles.data(), raw.data() + std::size_t(items) * 12, std::size_t(items2) * 12);
        for (const auto& p : base.positions)
            if (!p.allFinite())
                return error_ = where + ": non-finite base position", false;
        try
        {
            mesh_ = build_surface_mesh(base);
        }
        catch (const InvalidArgument& e)
        {
            return error_ = where + ": base mesh: " + e.what(), false;
        }
        has_mesh_ = true;
    }
    else
    {
        // A record takes at least 3 bytes: refuse counts the payload cannot hold.
        if (std::uint64_t(items) * 3 > usize)
            return error_ = where + ": record count does not match its size", false;
        // Each record is checked before it is applied, so a record that does
        // not fit (possible only in a crafted stream whose checksum still
        // verifies) stops decoding on a valid mesh, inside this block.
        if (!apply_records(raw, items))
        {
            error_ = where + ": " + error_;
            partial_block_ = true;
            return false;
        }
        records_applied_ += items;
    }
    blocks_.push_back(info);
    return true;
}

bool Decoder::apply_records(const std::string& data, std::uint32_t count)
{
    Cursor c{reinterpret_cast<const std::uint8_t*>(data.data()),
             reinterpret_cast<const std::uint8_t*>(data.data()) + data.size()};
    auto vertex = [&](std::uint64_t id) -> Vertex {
        if (id >= mesh_.vertices_size() || mesh_.is_deleted(Vertex(std::uint32_t(id))))
        {
            c.ok = false;
            return Vertex();
        }
        return Vertex(std::uint32_t(id));
    };
    for (std::uint32_t i = 0; i < count; ++i)
    {
        const auto type = RecordType(c.u8());
        try
        {
            switch (type)
            {
            case RecordType::vertex_split:
            {
                const Vertex kept = vertex(c.varint());
                const std::uint64_t l = c.varint(), r = c.varint();
                const Vertex wl = l ? vertex(l - 1) : Vertex(), wr = r ? vertex(r - 1) : Vertex();
                const Eigen::Vector3f predictor = kept.is_valid() ? mesh_.position(kept) : Eigen::Vector3f::Zero();
                const Eigen::Vector3f pn = c.pos_xor(predictor), pk = c.pos_xor(predictor);
                if (!c.ok || (!wl.is_valid() && !wr.is_valid()) || wl == kept || wr == kept || wl == wr)
                    return error_ = "bad vertex split record " + std::to_string(i), false;
                if ((wl.is_valid() && !mesh_.find_halfedge(kept, wl).is_valid()) ||
                    (wr.is_valid() && !mesh_.find_halfedge(kept, wr).is_valid()) ||
                    ((!wl.is_valid() || !wr.is_valid()) && !mesh_.is_boundary(kept)))
                    return error_ = "vertex split record " + std::to_string(i) + " does not fit the mesh", false;
                mesh_.vertex_split(kept, wl, wr, pn);
                mesh_.set_position(kept, pk);
                break;
            }
            case RecordType::edge_collapse:
            {
                const Vertex a = vertex(c.varint()), b = vertex(c.varint());
                const Halfedge h = c.ok ? mesh_.find_halfedge(a, b) : Halfedge();
                if (!h.is_valid() || !mesh_.is_collapse_ok(h))
                    return error_ = "collapse record " + std::to_string(i) + " does not fit the mesh", false;
                mesh_.collapse(h);
                break;
            }
            case RecordType::flip:
            {
                const Vertex a = vertex(c.varint()), b = vertex(c.varint());
                const Halfedge h = c.ok ? mesh_.find_halfedge(a, b) : Halfedge();
                if (!h.is_valid() || !mesh_.is_flip_ok(SurfaceMesh::edge(h)))
                    return error_ = "flip record " + std::to_string(i) + " does not fit the mesh", false;
                mesh_.flip(SurfaceMesh::edge(h));
                break;
            }
            case RecordType::move:
            {
                const Vertex v = vertex(c.varint());
                const Eigen::Vector3f p = c.pos_xor(v.is_valid() ? mesh_.position(v) : Eigen::Vector3f::Zero());
                if (!c.ok)
                    return error_ = "bad move record " + std::to_string(i), false;
                mesh_.set_position(v, p);
                break;
            }
            default:
                return error_ = "unknown record type " + std::to_string(int(type)), false;
            }
        }
        catch (const InvalidArgument& e)
        {
            return error_ = "record " + std::to_string(i) + ": " + e.what(), false;
        }
    }
    if (c.p != c.end)
        return error_ = "trailing bytes after the records", false;
    return true;
}

Decoder read_file(const std::filesystem::path& path, std::uint16_t stop_at_level)
{
    std::ifstream f(path, std::ios::binary);
    if (!f)
        throw InputError(path.string(), "cannot open");
    Decoder d(stop_at_level, path.string());
    std::vector<char> chunk(1 << 16);
    while (f && !d.stopped())
    {
        f.read(chunk.data(), std::streamsize(chunk.size()));
        if (f.gcount() > 0)
            d.feed(chunk.data(), std::size_t(f.gcount()));
    }
    d.finish();
    if (!d.has_mesh())
        throw InputError(path.string(), d.error());
    return d;
}

} // namespace meshres::stream
