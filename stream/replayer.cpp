// Copyright meshres developers. MIT licence.
// Random access replay: blocks are indexed up front (headers and checksums
// only), decoded when reached; backward steps undo journalled records.

#include "stream/replayer.h"

#include "core/error.h"
#include "core/metrics/edge_stats.h"
#include "stream/block_decode.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>

namespace meshres::stream {

Replayer::Replayer(std::string bytes, std::string name, const ReplayerOptions& options)
    : bytes_(std::move(bytes)), name_(std::move(name)), options_(options)
{
    std::string why;
    if (!index(why))
        throw InputError(name_, why);
}

Replayer Replayer::open(const std::filesystem::path& path, const ReplayerOptions& options)
{
    std::ifstream f = detail::open_stream_file(path);
    // The header first: a file that is not a stream is not read through.
    std::string bytes(kFileHeaderSize, '\0');
    f.read(bytes.data(), std::streamsize(bytes.size()));
    bytes.resize(std::size_t(f.gcount()));
    std::string why;
    detail::FileHeader h;
    const auto* header = reinterpret_cast<const std::uint8_t*>(bytes.data());
    if (bytes.size() == kFileHeaderSize && !detail::parse_file_header(header, h, why))
        throw InputError(path.string(), why);
    bytes.append(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    if (f.bad())
        throw InputError(path.string(), "read error");
    return Replayer(std::move(bytes), path.string(), options);
}

bool Replayer::index(std::string& why)
{
    const auto* data = reinterpret_cast<const std::uint8_t*>(bytes_.data());
    if (bytes_.size() < kFileHeaderSize)
        return why = "truncated inside the file header", false;
    detail::FileHeader h;
    if (!detail::parse_file_header(data, h, why))
        return false;
    info_ = detail::stream_info(h);
    std::uint64_t offset = kFileHeaderSize, records = 0;
    for (std::uint32_t i = 0; i < info_.blocks; ++i)
    {
        const std::string where = "block " + std::to_string(i) + ": ";
        detail::BlockHeader b;
        const detail::HeaderStatus status = detail::parse_block_header(data + offset, bytes_.size() - offset, b, why);
        if (status == detail::HeaderStatus::invalid)
        {
            error_ = where + why;
            break;
        }
        if (status == detail::HeaderStatus::incomplete || bytes_.size() - offset - b.header_size < b.stored_size)
        {
            error_ = "truncated: " + std::to_string(i) + " of " + std::to_string(info_.blocks) + " blocks complete";
            break;
        }
        if (!detail::block_checksum_ok(data + offset, b))
        {
            error_ = where + "checksum mismatch";
            break;
        }
        if ((i == 0) != (b.kind == BlockKind::base))
        {
            error_ = where + "unexpected block kind";
            break;
        }
        const BlockInfo info = detail::block_info(b, offset, records);
        if (i > 0 && info.records == 0)
        {
            // Never opened to replay: its state is the one before it, and
            // its sections must hold no record.
            std::string sections_why;
            detail::RecordDecoder empty;
            if (info.vertices != blocks_.back().vertices || info.faces != blocks_.back().faces)
            {
                error_ = where + "it holds no record, but its header says " + std::to_string(info.vertices) +
                         " vertices and " + std::to_string(info.faces) + " faces after it, not " +
                         std::to_string(blocks_.back().vertices) + " and " + std::to_string(blocks_.back().faces);
                break;
            }
            if (!detail::unpack_sections(data + offset + b.header_size, b.stored_size, b.raw_size,
                                         BlockKind::refinement, sections_, sections_why) ||
                !empty.open(sections_, 0, info_.quantization, detail::record_coding(info_), sections_why) ||
                !empty.consumed_exactly())
            {
                error_ = where + (sections_why.empty() ? "trailing bytes after the records" : sections_why);
                break;
            }
        }
        blocks_.push_back(info);
        records += blocks_.back().records;
        offset += b.header_size + b.stored_size;
    }
    if (blocks_.empty())
        return why = error_.empty() ? "no base block" : error_, false;
    if (error_.empty() && offset < bytes_.size())
        error_ = detail::trailing_bytes_error(offset, bytes_.size() - offset);
    available_ = records;
    reset_to_base(); // throws InputError when the base does not decode
    // Room for the vertex splits ahead. In a block, splits − collapses is the
    // change in vertex count and splits + collapses ≤ its records, which
    // bounds its splits; headers are not trusted with allocations, so the
    // total is also kept within the records present and one per byte of the
    // file (streams hold under 0.5 records per byte).
    std::uint64_t splits = 0, before = mesh_.mesh().n_vertices();
    for (std::size_t i = 1; i < blocks_.size(); ++i)
    {
        const std::int64_t r = blocks_[i].records, dv = std::int64_t(blocks_[i].vertices) - std::int64_t(before);
        splits += std::uint64_t(std::clamp<std::int64_t>((r + dv + 1) / 2, 0, r));
        before = blocks_[i].vertices;
    }
    reserved_splits_ = std::size_t(std::min<std::uint64_t>({splits, records, bytes_.size()}));
    mesh_.reserve(reserved_splits_);
    return true;
}

void Replayer::reset_to_base()
{
    const BlockInfo& b0 = blocks_.front();
    const auto* at = reinterpret_cast<const std::uint8_t*>(bytes_.data()) + b0.offset;
    detail::BlockHeader h;
    std::string why;
    detail::parse_block_header(at, b0.size, h, why);
    if (!detail::decode_base_block(h, at + h.header_size, info_, sections_, mesh_, why) ||
        !detail::counts_match(b0, mesh_, why))
        throw InputError(name_, "block 0: " + why);
    position_ = 0;
    journal_.clear();
    open_ = std::size_t(-1);
    if (reserved_splits_)
        mesh_.reserve(reserved_splits_);
}

std::size_t Replayer::block_of(std::uint64_t record) const
{
    // The last block starting at or before `record` that holds records.
    auto it = std::upper_bound(blocks_.begin(), blocks_.end(), record,
                               [](std::uint64_t r, const BlockInfo& b) { return r < b.first_record; });
    std::size_t b = std::size_t(it - blocks_.begin()) - 1;
    while (b > 0 && blocks_[b].records == 0)
        --b;
    return b;
}

bool Replayer::open_block(std::size_t b, std::uint64_t record)
{
    const BlockInfo& info = blocks_[b];
    const auto* at = reinterpret_cast<const std::uint8_t*>(bytes_.data()) + info.offset;
    detail::BlockHeader h;
    std::string why;
    detail::parse_block_header(at, info.size, h, why);
    const std::string where = "block " + std::to_string(b) + ": ";
    if (open_ != b)
    {
        open_ = std::size_t(-1);
        if (!detail::unpack_sections(at + h.header_size, h.stored_size, h.raw_size, BlockKind::refinement, sections_,
                                     why))
            return error_ = where + why, false;
    }
    if (!decoder_.open(sections_, h.items, info_.quantization, detail::record_coding(info_), why))
        return error_ = where + why, false;
    open_ = b;
    for (std::uint64_t r = info.first_record; r < record; ++r)
        if (!decoder_.skip(why))
            return open_ = std::size_t(-1), error_ = where + why, false;
    decoder_at_ = record;
    return true;
}

bool Replayer::advance(std::uint64_t until)
{
    // Most records continue the open block: skip the search for it.
    const bool in_open = open_ < blocks_.size() && decoder_at_ == position_ &&
                         position_ < blocks_[open_].first_record + blocks_[open_].records;
    const std::size_t b = in_open ? open_ : block_of(position_);
    if ((open_ != b || decoder_at_ != position_) && !open_block(b, position_))
    {
        available_ = position_;
        return false;
    }
    // The records of this block up to `until`, in one loop.
    const std::uint64_t block_end = blocks_[b].first_record + blocks_[b].records;
    const std::uint64_t end = std::max(position_ + 1, std::min(until, block_end));
    std::vector<detail::UndoEntry>* journal = options_.undo ? &journal_ : nullptr;
    std::string why;
    for (; position_ < end; ++position_, ++decoder_at_)
        if (!decoder_.apply(mesh_, journal, why))
        {
            error_ = "block " + std::to_string(b) + ": record " + std::to_string(position_ - blocks_[b].first_record) +
                     ": " + why;
            available_ = position_;
            open_ = std::size_t(-1);
            return false;
        }
    if (decoder_at_ == block_end)
    {
        if (!decoder_.consumed_exactly())
        {
            error_ = "block " + std::to_string(b) + ": trailing bytes after the records";
            available_ = position_;
        }
        else if (!detail::counts_match(blocks_[b], mesh_, why))
        {
            error_ = "block " + std::to_string(b) + ": " + why;
            available_ = position_;
        }
    }
    return true;
}

bool Replayer::undo_one()
{
    if (journal_.empty())
        return false;
    try
    {
        mesh_.undo(journal_.back());
    }
    catch (const InvalidArgument&)
    {
        return false; // cannot happen for a stream this writer made; the caller replays
    }
    journal_.pop_back();
    --position_;
    return true;
}

bool Replayer::step_to(std::uint64_t record)
{
    if (record < position_)
    {
        while (position_ > record && undo_one())
        {
        }
        if (position_ > record)
            reset_to_base();
    }
    while (position_ < record && position_ < available_)
        if (!advance(std::min(record, available_)))
            return false;
    // Beyond the records present: the stream is no worse for the asking, so
    // error() keeps saying only why they end there (if they end early).
    return position_ >= record;
}

double Replayer::resolution() const
{
    return edge_length_stats(mesh_.mesh()).median;
}

std::uint64_t Replayer::seek_level(std::uint16_t level)
{
    for (const BlockInfo& b : blocks_)
        if (b.ends_level && b.level == level)
        {
            if (!step_to(b.first_record + b.records))
                throw InputError(name_, error_);
            return position_;
        }
    throw InvalidArgument(name_ + ": the stream holds no complete level " +
                          (level == kInputLevel ? std::string("'input'") : std::to_string(level)));
}

std::uint64_t Replayer::seek_max_error(double e)
{
    float smallest = INFINITY;
    for (const BlockInfo& b : blocks_)
    {
        if (b.first_record + b.records > available_)
            break;
        if (double(b.error) <= e)
        {
            if (!step_to(b.first_record + b.records))
                throw InputError(name_, error_);
            return position_;
        }
        smallest = std::min(smallest, b.error);
    }
    char bound[64];
    std::snprintf(bound, sizeof bound, "%g (the smallest is %g)", e, double(smallest));
    throw InvalidArgument(name_ + ": no state of the stream has an error bound of at most " + bound);
}

template <class Count>
std::uint64_t Replayer::seek_count(std::size_t n, Count count)
{
    if (!step_to(0))
        throw InputError(name_, error_);
    std::uint64_t best = 0;
    std::size_t best_count = count(mesh_.mesh());
    while (best_count < n && position_ < available_ && advance(position_ + 1))
    {
        const std::size_t c = count(mesh_.mesh());
        if (c > best_count)
        {
            best = position_;
            best_count = c;
        }
    }
    if (best_count >= n)
        return position_;
    step_to(best);
    return position_;
}

std::uint64_t Replayer::seek_vertices(std::size_t n)
{
    return seek_count(n, [](const SurfaceMesh& m) { return m.n_vertices(); });
}

std::uint64_t Replayer::seek_faces(std::size_t n)
{
    return seek_count(n, [](const SurfaceMesh& m) { return m.n_faces(); });
}

std::uint64_t Replayer::seek_resolution(double length)
{
    // Block boundaries (state index, header resolution), coarse to fine.
    std::vector<std::pair<std::uint64_t, double>> ends;
    for (const BlockInfo& b : blocks_)
        if (b.first_record + b.records <= available_)
            ends.push_back({b.first_record + b.records, double(b.resolution)});
    std::size_t j = 0;
    while (j < ends.size() && ends[j].second > length)
        ++j;
    auto measure = [&](std::uint64_t state) {
        if (!step_to(state))
            throw InputError(name_, error_);
        return resolution();
    };
    if (j == 0)
        return measure(0), position_; // nothing is coarser than the base
    if (j == ends.size())
    {
        // Finer than every block boundary says: the finest of them.
        std::size_t best = 0;
        for (std::size_t i = 1; i < ends.size(); ++i)
            if (ends[i].second < ends[best].second)
                best = i;
        measure(ends[best].first);
        return position_;
    }
    // Intermediate block headers carry a sampled median: correct the
    // bracket with measured ones before searching inside it.
    std::uint64_t lo = ends[j - 1].first, hi = ends[j].first;
    double m_lo = measure(lo), m_hi = measure(hi);
    while (m_lo < length && j > 1)
    {
        --j;
        hi = lo;
        m_hi = m_lo;
        lo = ends[j - 1].first;
        m_lo = measure(lo);
    }
    while (m_hi > length && j + 1 < ends.size())
    {
        ++j;
        lo = hi;
        m_lo = m_hi;
        hi = ends[j].first;
        m_hi = measure(hi);
    }
    if (m_lo >= length && m_hi <= length)
        while (hi - lo > 1)
        {
            const std::uint64_t mid = lo + (hi - lo) / 2;
            const double m = measure(mid);
            (m >= length ? lo : hi) = mid;
            (m >= length ? m_lo : m_hi) = m;
        }
    measure(std::abs(m_lo - length) <= std::abs(m_hi - length) ? lo : hi);
    return position_;
}

} // namespace meshres::stream
