// Copyright meshres developers. MIT licence.
// Incremental stream reader. Every count is checked against the bytes that
// hold it before anything is allocated, every header and payload against
// its checksum before it is used; the first problem ends decoding at the
// last good state.

#include "core/error.h"
#include "stream/base_codec.h"
#include "stream/block_decode.h"
#include "stream/format.h"
#include "stream/records.h"
#include "stream/stream.h"

#include <fstream>

namespace meshres::stream {

namespace detail {

StreamInfo stream_info(const FileHeader& h)
{
    StreamInfo s;
    s.levels = h.levels;
    s.blocks = h.blocks;
    s.records = h.records;
    s.bbox_min = Eigen::Vector3f(h.bbox_min[0], h.bbox_min[1], h.bbox_min[2]);
    s.bbox_max = Eigen::Vector3f(h.bbox_max[0], h.bbox_max[1], h.bbox_max[2]);
    s.quantization = h.quantization();
    s.split_modes = h.split_modes();
    s.kept_by_equation4 = h.kept_by_equation4();
    s.right_wing_by_opposition = h.right_wing_by_opposition();
    s.cell_bits = h.cell_bits;
    return s;
}

RecordCoding record_coding(const StreamInfo& info)
{
    return RecordCoding{info.split_modes ? SplitPrediction::per_split : SplitPrediction::mirror,
                        info.kept_by_equation4, info.cell_bits, info.right_wing_by_opposition};
}

BlockInfo block_info(const BlockHeader& b, std::uint64_t offset, std::uint64_t first_record)
{
    BlockInfo info;
    info.offset = offset;
    info.size = b.header_size + b.stored_size;
    info.base = b.kind == BlockKind::base;
    info.ends_level = (b.flags & kBlockEndsLevel) != 0;
    info.level = b.level;
    info.records = info.base ? 0 : b.items;
    info.vertices = b.vertices;
    info.faces = b.faces;
    info.first_record = first_record;
    info.resolution = b.resolution;
    info.error = b.error;
    return info;
}

std::ifstream open_stream_file(const std::filesystem::path& path)
{
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec)
        throw InputError(path.string(), "cannot open: " + ec.message());
    if (status.type() != std::filesystem::file_type::regular)
        throw InputError(path.string(), status.type() == std::filesystem::file_type::directory
                                            ? "is a directory, not a stream file"
                                            : "is not a regular file");
    std::ifstream f(path, std::ios::binary);
    if (!f)
        throw InputError(path.string(), "cannot open");
    return f;
}

bool counts_match(const BlockInfo& block, const ReplayMesh& mesh, std::string& why)
{
    const std::size_t v = mesh.mesh().n_vertices(), f = mesh.mesh().n_faces();
    if (v == block.vertices && f == block.faces)
        return true;
    why = "its header says " + std::to_string(block.vertices) + " vertices and " + std::to_string(block.faces) +
          " faces after it, its records give " + std::to_string(v) + " and " + std::to_string(f);
    return false;
}

std::string trailing_bytes_error(std::uint64_t end, std::uint64_t count)
{
    return (count ? std::to_string(count) + " bytes" : std::string("bytes")) +
           " after the last block, which ends at byte " + std::to_string(end) + " (a damaged or concatenated file)";
}

bool decode_base_block(const BlockHeader& b, const std::uint8_t* payload, const StreamInfo& info,
                       std::vector<std::string>& sections, ReplayMesh& mesh, std::string& why)
{
    if (!unpack_sections(payload, b.stored_size, b.raw_size, BlockKind::base, sections, why))
        return false;
    BaseMesh base;
    if (!decode_base(sections, b.items, b.items2, info.quantization, base, why))
        return false;
    try
    {
        mesh.reset(base.mesh, base.grid, info.quantization, record_coding(info));
    }
    catch (const InvalidArgument& e)
    {
        return why = std::string("base mesh: ") + e.what(), false;
    }
    return true;
}

} // namespace detail

Decoder::Decoder(std::uint16_t stop_at_level, std::string name) : name_(std::move(name)), stop_level_(stop_at_level) {}

std::size_t Decoder::feed(const void* data, std::size_t size)
{
    if (complete() && error_.empty() && size > 0)
    {
        // The stream has ended: more bytes mean a damaged or concatenated file.
        error_ = detail::trailing_bytes_error(offset_base_ + consumed_, 0);
        return 0;
    }
    if (stopped())
        return 0;
    buffer_.insert(buffer_.end(), static_cast<const std::uint8_t*>(data), static_cast<const std::uint8_t*>(data) + size);
    std::size_t applied = 0;
    if (!header_read_)
    {
        if (buffer_.size() < kFileHeaderSize)
        {
            // A wrong magic or version is clear from the first bytes.
            if (buffer_.size() >= 6)
            {
                detail::FileHeader h;
                std::string why;
                std::vector<std::uint8_t> padded(buffer_);
                padded.resize(kFileHeaderSize, 0);
                if (!detail::parse_file_header(padded.data(), h, why) && why.find("checksum") == std::string::npos)
                    error_ = why;
            }
            return 0;
        }
        detail::FileHeader h;
        if (!detail::parse_file_header(buffer_.data(), h, error_))
            return 0;
        info_ = detail::stream_info(h);
        header_read_ = true;
        consumed_ = kFileHeaderSize;
    }
    while (!stopped() && blocks_.size() < info_.blocks)
    {
        const std::uint8_t* bh = buffer_.data() + consumed_;
        detail::BlockHeader b;
        std::string why;
        const detail::HeaderStatus status = detail::parse_block_header(bh, buffer_.size() - consumed_, b, why);
        if (status == detail::HeaderStatus::incomplete)
            break; // wait for the rest of the header
        if (status == detail::HeaderStatus::invalid)
        {
            error_ = "block " + std::to_string(blocks_.size()) + ": " + why;
            break;
        }
        if (buffer_.size() - consumed_ - b.header_size < b.stored_size)
            break; // wait for the rest of the block
        if (!decode_block(bh, b))
            break;
        consumed_ += b.header_size + b.stored_size;
        ++applied;
        // kInputLevel decodes all: a crafted block of that level inside the stream does not stop it.
        if (stop_level_ != kInputLevel && blocks_.back().ends_level && blocks_.back().level == stop_level_)
            stopped_ = true;
    }
    if (complete() && error_.empty() && consumed_ < buffer_.size())
        error_ = detail::trailing_bytes_error(offset_base_ + consumed_, buffer_.size() - consumed_);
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
                           : "truncated: " + std::to_string(blocks_.size()) + " of " + std::to_string(info_.blocks) +
                                 " blocks complete";
}

bool Decoder::decode_block(const std::uint8_t* bh, const detail::BlockHeader& b)
{
    const std::string where = "block " + std::to_string(blocks_.size()) + ": ";
    std::string why;
    const std::uint8_t* payload = bh + b.header_size;
    if (!detail::block_checksum_ok(bh, b))
        return error_ = where + "checksum mismatch", false;
    const BlockInfo info = detail::block_info(b, offset_base_ + consumed_, records_applied_);
    if (blocks_.empty() != info.base)
        return error_ = where + "unexpected block kind", false;
    if (info.base)
    {
        if (!detail::decode_base_block(b, payload, info_, sections_, mesh_, why))
            return error_ = where + why, false;
        has_mesh_ = true;
    }
    else
    {
        detail::RecordDecoder dec;
        if (!detail::unpack_sections(payload, b.stored_size, b.raw_size, BlockKind::refinement, sections_, why) ||
            !dec.open(sections_, b.items, info_.quantization, detail::record_coding(info_), why))
            return error_ = where + why, false;
        // Each record is checked before it is applied, so a record that does
        // not fit (possible only in a crafted stream whose checksum still
        // verifies) stops decoding on a valid mesh, inside this block.
        for (std::uint32_t i = 0; i < b.items; ++i)
            if (!dec.apply(mesh_, nullptr, why))
            {
                partial_block_ = i > 0;
                records_applied_ += i;
                return error_ = where + "record " + std::to_string(i) + ": " + why, false;
            }
        records_applied_ += b.items; // applied, whatever follows
        if (!dec.consumed_exactly())
            return error_ = where + "trailing bytes after the records", partial_block_ = b.items > 0, false;
    }
    if (!detail::counts_match(info, mesh_, why))
        return error_ = where + why, partial_block_ = !info.base && b.items > 0, false;
    blocks_.push_back(info);
    return true;
}

Decoder read_file(const std::filesystem::path& path, std::uint16_t stop_at_level)
{
    std::ifstream f = detail::open_stream_file(path);
    Decoder d(stop_at_level, path.string());
    std::vector<char> chunk(1 << 16);
    while (f && !d.stopped() && d.error().empty()) // an error ends the reading, not only the decoding
    {
        f.read(chunk.data(), std::streamsize(chunk.size()));
        if (f.gcount() > 0)
            d.feed(chunk.data(), std::size_t(f.gcount()));
    }
    if (d.complete() && d.error().empty())
    {
        // Stopped at the last block: anything after it is an error.
        f.read(chunk.data(), 1);
        if (f.gcount() > 0)
            d.feed(chunk.data(), std::size_t(f.gcount()));
    }
    d.finish();
    if (!d.has_mesh())
        throw InputError(path.string(), d.error());
    return d;
}

} // namespace meshres::stream
