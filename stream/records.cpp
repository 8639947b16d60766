// Copyright meshres developers. MIT licence.
// Refinement records: the first vertex as a delta from the previous
// record's, other vertices as indices into its canonical ring (a mirrored
// split's left wing by distance: WingsByDistance), positions as residuals of
// the ReplayMesh predictors.

#include "stream/records.h"

#include "core/error.h"

#include <algorithm>
#include <bit>

namespace meshres::stream::detail {

namespace {

// Bucket bound of a first vertex (or gap): vertex numbers are 32-bit.
constexpr unsigned kCenterBucket = 32;

// The right wing relative to the left one: splits mostly cut a ring in
// halves, so the offset is coded around half the valence.
std::uint64_t wing_right_code(int il, int ir, int n)
{
    if (il < 0)
        return std::uint64_t(ir);
    if (ir < 0)
        return 0;
    return 1 + zigzag(std::int64_t((ir - il + n) % n) - n / 2);
}

// A wing key: the distance key (below 2^42) above the ring index.
constexpr unsigned kIndexBits = 21;
constexpr std::uint64_t kIndexMask = (std::uint64_t(1) << kIndexBits) - 1;
constexpr std::uint64_t kTaken = ~std::uint64_t(0);

// Calls each(key) for the keys of the ring's entries (WingsByDistance::keys_), in ring order.
template <class Each>
void for_each_distance_key(const ReplayMesh& m, Vertex kept, std::span<const Halfedge> ring, Each&& each)
{
    const std::size_t n = ring.size();
    if (m.quantized())
    {
        // Squared grid distances are below 3 * 4^bits: those of grids finer
        // than 20 bits lose their low bits.
        const unsigned shift = 2 * unsigned(std::max(0, m.quantization().bits - 20));
        const std::uint32_t* ids = m.ring_ids().data();
        const auto& c = m.grid_point(kept);
        for (std::size_t i = 0; i < n; ++i)
        {
            const auto& g = m.grid_point(Vertex(ids[i]));
            const std::int64_t x = std::int64_t(g[0]) - c[0], y = std::int64_t(g[1]) - c[1],
                               z = std::int64_t(g[2]) - c[2];
            each(((std::uint64_t(x * x) + std::uint64_t(y * y) + std::uint64_t(z * z)) >> shift << kIndexBits) | i);
        }
        return;
    }
    // The bits of a non-negative float order as the float does.
    const std::uint32_t* ids = m.ring_ids().data(); // to_vertex(ring[i]), without the load
    const Eigen::Vector3f& c = m.mesh().position(kept);
    for (std::size_t i = 0; i < n; ++i)
    {
        const Eigen::Vector3f& p = m.mesh().position(Vertex(ids[i]));
        double d = 0;
        for (int k = 0; k < 3; ++k)
        {
            const double x = double(p[k]) - double(c[k]);
            d += x * x;
        }
        each((std::uint64_t(std::bit_cast<std::uint32_t>(float(d))) << kIndexBits) | i);
    }
}

// Calls each(key) for the ring's entries other than the left wing il, in ring
// order: the key orders them by distance from the point opposite the left
// wing at half its distance, k − (left − k) / 2 (as |2 e_i + e_left|², e the
// offsets from k), where a mirrored split's right wing mostly is.
template <class Each>
void for_each_opposite_key(const ReplayMesh& m, Vertex kept, std::span<const Halfedge> ring, int il, Each&& each)
{
    const std::size_t n = ring.size();
    if (m.quantized())
    {
        // |2 e_i + e_left| < 3 · 2^bits per axis: grids finer than 19 bits
        // lose low bits, so that three squares stay below 2^43.
        const unsigned shift = unsigned(std::max(0, m.quantization().bits - 19));
        const std::uint32_t* ids = m.ring_ids().data();
        const auto& c = m.grid_point(kept);
        const auto& l = m.grid_point(Vertex(ids[il]));
        const std::int64_t lx = std::int64_t(l[0]) - c[0], ly = std::int64_t(l[1]) - c[1], lz = std::int64_t(l[2]) - c[2];
        for (std::size_t i = 0; i < n; ++i)
        {
            if (int(i) == il)
                continue;
            const auto& g = m.grid_point(Vertex(ids[i]));
            const std::int64_t x = (2 * (std::int64_t(g[0]) - c[0]) + lx) >> shift,
                               y = (2 * (std::int64_t(g[1]) - c[1]) + ly) >> shift,
                               z = (2 * (std::int64_t(g[2]) - c[2]) + lz) >> shift;
            each(((std::uint64_t(x * x) + std::uint64_t(y * y) + std::uint64_t(z * z)) << kIndexBits) | i);
        }
        return;
    }
    const std::uint32_t* ids = m.ring_ids().data();
    const Eigen::Vector3f& c = m.mesh().position(kept);
    const Eigen::Vector3f& l = m.mesh().position(Vertex(ids[il]));
    for (std::size_t i = 0; i < n; ++i)
    {
        if (int(i) == il)
            continue;
        const Eigen::Vector3f& p = m.mesh().position(Vertex(ids[i]));
        double d = 0;
        for (int k = 0; k < 3; ++k)
        {
            const double x = 2.0 * (double(p[k]) - double(c[k])) + (double(l[k]) - double(c[k]));
            d += x * x;
        }
        each((std::uint64_t(std::bit_cast<std::uint32_t>(float(d))) << kIndexBits) | i);
    }
}

} // namespace

bool WingsByDistance::load(const ReplayMesh& m, Vertex kept, std::span<const Halfedge> ring)
{
    const std::size_t n = ring.size();
    if (n > kIndexMask)
        return false;
    if (keys_.size() < n)
    {
        keys_.resize(n);
        scratch_.resize(n);
    }
    n_ = int(n);
    std::uint64_t* keys = keys_.data();
    for_each_distance_key(m, kept, ring, [&](std::uint64_t key) { *keys++ = key; });
    return true;
}

namespace {

// The ring index of the key of rank R, in one pass: the R + 1 smallest keys
// so far, in order, each key passing down the list as a branchless
// insertion (keys are distinct: their low bits are the index).
template <std::size_t R, class ForEachKey> int key_of_rank(ForEachKey&& for_each_key)
{
    std::uint64_t least[R + 1];
    std::fill(least, least + R + 1, kTaken);
    for_each_key([&](std::uint64_t key) {
        for (std::size_t j = 0; j <= R; ++j) // unrolled: R is a constant
        {
            const std::uint64_t held = least[j];
            const bool less = key < held; // selects, not branches: the order is a coin toss
            least[j] = less ? key : held;
            key = less ? held : key;
        }
    });
    return int(least[R] & kIndexMask);
}

// key_of_rank for a rank known at run time, below WingsByDistance::kFewRanks.
template <class ForEachKey> int key_of_small_rank(std::uint64_t rank, ForEachKey&& for_each_key)
{
    switch (rank)
    {
    case 0:
        return key_of_rank<0>(for_each_key);
    case 1:
        return key_of_rank<1>(for_each_key);
    case 2:
        return key_of_rank<2>(for_each_key);
    case 3:
        return key_of_rank<3>(for_each_key);
    default:
        return -1;
    }
}

} // namespace

int WingsByDistance::nearest(const ReplayMesh& m, Vertex kept, std::span<const Halfedge> ring, std::uint64_t rank)
{
    if (ring.empty() || ring.size() > kIndexMask || rank >= ring.size())
        return -1;
    return key_of_small_rank(rank, [&](auto&& each) { for_each_distance_key(m, kept, ring, each); });
}

bool WingsByDistance::load_opposite(const ReplayMesh& m, Vertex kept, std::span<const Halfedge> ring, int left)
{
    const std::size_t n = ring.size();
    if (n > kIndexMask || left < 0 || std::size_t(left) >= n)
        return false;
    if (keys_.size() < n)
    {
        keys_.resize(n);
        scratch_.resize(n);
    }
    n_ = int(n) - 1;
    std::uint64_t* keys = keys_.data();
    for_each_opposite_key(m, kept, ring, left, [&](std::uint64_t key) { *keys++ = key; });
    return true;
}

int WingsByDistance::opposite(const ReplayMesh& m, Vertex kept, std::span<const Halfedge> ring, int left,
                              std::uint64_t rank)
{
    if (ring.size() > kIndexMask || left < 0 || std::size_t(left) >= ring.size() || rank + 1 >= ring.size())
        return -1;
    return key_of_small_rank(rank, [&](auto&& each) { for_each_opposite_key(m, kept, ring, left, each); });
}

std::uint64_t WingsByDistance::rank_of(int i) const
{
    // The key of ring index i (its low bits), then how many are smaller.
    std::uint64_t key = kTaken;
    for (int j = 0; j < n_; ++j)
        if ((keys_[std::size_t(j)] & kIndexMask) == std::uint64_t(i))
            key = keys_[std::size_t(j)];
    std::uint64_t r = 0;
    for (int j = 0; j < n_; ++j)
        r += keys_[std::size_t(j)] < key;
    return r;
}

int WingsByDistance::at_rank(std::uint64_t rank)
{
    const int n = n_;
    if (rank >= std::uint64_t(n))
        return -1;
    std::uint64_t* ks = scratch_.data();
    std::copy(keys_.data(), keys_.data() + n, ks);
    std::nth_element(ks, ks + rank, ks + n);
    return int(ks[rank] & kIndexMask);
}

RecordEncoder::RecordEncoder() : sec_(kRefinementSections) {}

void RecordEncoder::put_head(const ReplayMesh& m, RecordType type, Vertex v)
{
    // Inside a wave the writer sorts records by type and rank of the first
    // vertex (VertexCells): a run of one type has increasing ranks, coded as
    // gaps. The type byte's top bit starts a new run, whose rank is absolute.
    const std::uint32_t rank = m.cells().rank(v.idx);
    const bool run = count_ > 0 && type == prev_type_ && rank > prev_rank_;
    sec_[kSecTypes].push_back(char(std::uint8_t(type) | (run ? 0 : kRunStart)));
    put_bucket(sec_[kSecCenters], raw_, run ? rank - prev_rank_ - 1 : rank);
    prev_rank_ = rank;
    prev_type_ = type;
    ++count_;
}

int RecordEncoder::ring_index(const ReplayMesh& m, std::span<const Halfedge> ring, Vertex other) const
{
    for (std::size_t i = 0; i < ring.size(); ++i)
        if (m.mesh().to_vertex(ring[i]) == other)
            return int(i);
    throw InvalidArgument("stream: a record's vertices are not neighbours");
}

void RecordEncoder::put_residuals(unsigned section, const ReplayMesh& m, const std::uint64_t r[3])
{
    for (int k = 0; k < 3; ++k)
    {
        if (unsigned(std::bit_width(r[k])) > m.residual_max_bucket())
            throw InvalidArgument("stream: a position residual is out of range");
        put_bucket(sec_[position_bucket_section(section, k, m.quantized(), m.coding().kept_by_equation4)], raw_, r[k]);
    }
}

namespace {

// A vertex split's residuals: the new vertex's and (mirrored, shifted) the kept one's.
struct SplitResiduals
{
    std::uint64_t new_vertex[3] = {0, 0, 0}, kept[3] = {0, 0, 0};
    ReplayMesh::ShareStep step; // of the new vertex's prediction
    unsigned bits() const
    {
        unsigned b = 0;
        for (int i = 0; i < 3; ++i)
            b += unsigned(std::bit_width(new_vertex[i]) + std::bit_width(kept[i]));
        return b;
    }
};

} // namespace

bool RecordEncoder::split(ReplayMesh& m, Vertex kept, Vertex wl, Vertex wr, const Eigen::Vector3f& new_pos,
                          const Eigen::Vector3f& kept_pos)
{
    if (!m.is_live(kept.idx) || (!wl.is_valid() && !wr.is_valid()) ||
        ((!wl.is_valid() || !wr.is_valid()) && !m.mesh().is_boundary(kept)))
        throw InvalidArgument("stream: a vertex split does not fit the mesh");
    // ring(kept) stays the last ring computed until split() below.
    const auto ring = m.ring(kept);
    const int n = int(ring.size());
    int il = wl.is_valid() ? ring_index(m, ring, wl) : -1;
    int ir = wr.is_valid() ? ring_index(m, ring, wr) : -1;
    const FanPlane plane = m.fan_plane();
    const bool interior = il >= 0 && ir >= 0;
    VertexPos pn = m.storable(new_pos), pk = m.storable(kept_pos);
    const VertexPos now = m.position(kept);
    // A shifted kept vertex is predicted first, and the new one from its new
    // place; otherwise the new vertex comes first.
    auto residuals_for = [&](KeptVertex k) {
        SplitResiduals r;
        if (k == KeptVertex::shifted)
        {
            m.residuals(pk, m.predict_kept(kept, pn, k, plane, il, ir), plane, now, r.kept);
            m.residuals(pn, m.predict_new(il, ir, k, pk, r.step), plane, pk, r.new_vertex);
            return r;
        }
        m.residuals(pn, m.predict_new(il, ir, k, now, r.step), plane, now, r.new_vertex);
        if (k == KeptVertex::mirrored)
            m.residuals(pk, m.predict_kept(kept, pn, k, plane, il, ir), m.kept_plane(plane, k), now, r.kept);
        return r;
    };
    KeptVertex mode = KeptVertex::mirrored;
    SplitResiduals r;
    if (!m.split_modes())
    {
        mode = m.implied_mode(kept, interior);
        r = residuals_for(mode);
    }
    else
    {
        if (m.quantized() ? pk.q == now.q : pk.p == now.p)
        {
            mode = KeptVertex::stays;
            r = residuals_for(mode);
        }
        else
        {
            // Mirrored or shifted: whichever codes both positions in fewer
            // bits (an equation-4 collapse, or a half-edge one plus relaxation).
            const SplitResiduals shifted = residuals_for(KeptVertex::shifted),
                                 mirrored = residuals_for(KeptVertex::mirrored);
            mode = shifted.bits() < mirrored.bits() ? KeptVertex::shifted : KeptVertex::mirrored;
            r = mode == KeptVertex::shifted ? shifted : mirrored;
        }
    }
    put_head(m, RecordType::vertex_split, kept);
    bool swapped = false;
    if (interior && mode == KeptVertex::mirrored)
    {
        if (!wings_.load(m, kept, ring))
            throw InvalidArgument("stream: a vertex split's kept vertex has too many neighbours");
        const std::uint64_t rank_left = wings_.rank_of(il), rank_right = wings_.rank_of(ir);
        if (rank_right < rank_left)
        {
            // The nearer wing is the left one: the new vertex takes kept's
            // other side and position, and kept the new vertex's.
            std::swap(il, ir);
            std::swap(pn, pk);
            r = residuals_for(mode);
            swapped = true;
        }
        put_varint(sec_[kSecWingLeft], std::min(rank_left, rank_right));
        if (m.coding().right_wing_by_opposition)
        {
            // The right wing by its distance from the point opposite the left one.
            if (!wings_.load_opposite(m, kept, ring, il))
                throw InvalidArgument("stream: a vertex split's kept vertex has too many neighbours");
            put_varint(sec_[kSecWingRight], 1 + wings_.rank_of(ir));
        }
        else
            put_varint(sec_[kSecWingRight], wing_right_code(il, ir, n));
    }
    else
    {
        put_varint(sec_[kSecWingLeft], std::uint64_t(il >= 0 ? il : n));
        put_varint(sec_[kSecWingRight], wing_right_code(il, ir, n));
    }
    if (m.split_modes())
        sec_[kSecKeptPos].push_back(char(mode));
    // The raw bits follow the order of prediction when a mode byte says it;
    // an implied mode is known only with the mesh, which reading the fields
    // does not need, so the new vertex then always comes first.
    const bool kept_first = mode == KeptVertex::shifted && m.split_modes();
    if (kept_first)
        put_residuals(kSecKeptPos, m, r.kept);
    put_residuals(kSecNewPos, m, r.new_vertex);
    if (!kept_first && mode != KeptVertex::stays)
        put_residuals(kSecKeptPos, m, r.kept);
    m.split(kept, il, ir, pn, pk, r.step, nullptr);
    return swapped;
}

void RecordEncoder::collapse(ReplayMesh& m, Vertex removed, Vertex into)
{
    if (!m.is_live(removed.idx))
        throw InvalidArgument("stream: a collapse does not fit the mesh");
    const auto ring = m.ring(removed, ReplayMesh::RingFor::connectivity);
    const int i = ring_index(m, ring, into);
    const Halfedge h = ring[std::size_t(i)];
    if (!m.mesh().is_collapse_ok(h))
        throw InvalidArgument("stream: a collapse is not allowed here");
    put_head(m, RecordType::edge_collapse, removed);
    put_varint(sec_[kSecRingOther], std::uint64_t(i));
    m.collapse(h, nullptr);
}

void RecordEncoder::flip(ReplayMesh& m, Vertex a, Vertex b)
{
    if (!m.is_live(a.idx))
        throw InvalidArgument("stream: a flip does not fit the mesh");
    const auto ring = m.ring(a, ReplayMesh::RingFor::connectivity);
    const int i = ring_index(m, ring, b);
    const Edge e = SurfaceMesh::edge(ring[std::size_t(i)]);
    if (!m.mesh().is_flip_ok(e))
        throw InvalidArgument("stream: a flip is not allowed here");
    put_head(m, RecordType::flip, a);
    put_varint(sec_[kSecRingOther], std::uint64_t(i));
    m.flip(e, nullptr);
}

void RecordEncoder::move(ReplayMesh& m, Vertex v, const Eigen::Vector3f& p)
{
    if (!m.is_live(v.idx))
        throw InvalidArgument("stream: a move does not fit the mesh");
    put_head(m, RecordType::move, v);
    const VertexPos pv = m.storable(p);
    std::uint64_t r[3];
    m.ring(v);
    const VertexPos now = m.position(v);
    m.residuals(pv, now, m.fan_plane(), now, r);
    put_residuals(kSecMovePos, m, r);
    m.move(v, pv, nullptr);
}

std::vector<std::string> RecordEncoder::take()
{
    sec_[kSecRawBits] = raw_.take();
    std::vector<std::string> out(kRefinementSections);
    out.swap(sec_);
    prev_rank_ = 0;
    prev_type_ = RecordType::move;
    count_ = 0;
    return out;
}

bool RecordDecoder::open(const std::vector<std::string>& s, std::uint32_t count, const Quantization& quantization,
                         const RecordCoding& coding, std::string& why)
{
    if (s.size() != kRefinementSections)
        return why = "unexpected section count", false;
    // One type byte and one center bucket per record: refuse counts the
    // sections cannot hold before decoding anything.
    if (s[kSecTypes].size() != count || s[kSecCenters].size() != count)
        return why = "record count does not match the sections", false;
    for (unsigned i = 0; i < kRefinementSections; ++i)
    {
        const auto* p = reinterpret_cast<const std::uint8_t*>(s[i].data());
        if (i == kSecRawBits)
            raw_ = BitReader(p, s[i].size());
        else
            sec_[i] = ByteCursor{p, p + s[i].size(), true};
    }
    residual_bucket_ = residual_max_bucket(quantization);
    quantized_ = quantization.enabled();
    split_modes_ = coding.prediction == SplitPrediction::per_split;
    kept_by_equation4_ = coding.kept_by_equation4 && quantized_;
    right_wing_by_opposition_ = coding.right_wing_by_opposition;
    remaining_ = count;
    prev_rank_ = 0;
    has_ahead_ = false;
    return true;
}

bool RecordDecoder::take(Fields& f, std::string& why)
{
    if (!has_ahead_)
        return read(f, why);
    has_ahead_ = false;
    if (!ahead_ok_)
        return why = ahead_why_, false;
    f = ahead_;
    return true;
}

bool RecordDecoder::read(Fields& f, std::string& why)
{
    if (remaining_ == 0)
        return why = "no record left in the block", false;
    const std::uint8_t head = sec_[kSecTypes].u8();
    f.type = RecordType(head & ~kRunStart);
    const std::uint64_t code = get_bucket(sec_[kSecCenters], raw_, kCenterBucket);
    const std::int64_t rank = (head & kRunStart) ? std::int64_t(code) : prev_rank_ + 1 + std::int64_t(code);
    if (rank > std::int64_t(Vertex::invalid_index) - 1)
        return why = "bad vertex rank", false;
    f.rank = std::uint64_t(rank);
    // Unrolled (a branch on k in a loop is a misprediction per position):
    // only the third bucket's section can differ (position_bucket_section).
    auto residuals = [&](unsigned section, std::uint64_t* out) {
        ByteCursor& own = sec_[section];
        ByteCursor& third = sec_[position_bucket_section(section, 2, quantized_, kept_by_equation4_)];
        out[0] = get_bucket(own, raw_, residual_bucket_);
        out[1] = get_bucket(own, raw_, residual_bucket_);
        out[2] = get_bucket(third, raw_, residual_bucket_);
    };
    switch (f.type)
    {
    case RecordType::vertex_split:
        f.code[0] = sec_[kSecWingLeft].varint();
        f.code[1] = sec_[kSecWingRight].varint();
        f.mode = KeptVertex::mirrored;
        if (split_modes_)
        {
            const std::uint8_t mode = sec_[kSecKeptPos].u8();
            if (mode > std::uint8_t(KeptVertex::shifted))
                return why = "vertex split: bad kept-vertex mode", false;
            f.mode = KeptVertex(mode);
        }
        if (f.mode == KeptVertex::shifted)
            residuals(kSecKeptPos, f.res + 3);
        residuals(kSecNewPos, f.res);
        if (f.mode == KeptVertex::mirrored)
            residuals(kSecKeptPos, f.res + 3);
        break;
    case RecordType::edge_collapse:
    case RecordType::flip:
        f.code[0] = sec_[kSecRingOther].varint();
        break;
    case RecordType::move:
        residuals(kSecMovePos, f.res);
        break;
    default:
        return why = "unknown record type " + std::to_string(int(f.type)), false;
    }
    bool ok = sec_[kSecTypes].ok && sec_[kSecCenters].ok;
    switch (f.type)
    {
    case RecordType::vertex_split:
        ok = ok && sec_[kSecWingLeft].ok && sec_[kSecWingRight].ok && sec_[kSecNewPos].ok && sec_[kSecKeptPos].ok;
        break;
    case RecordType::move:
        ok = ok && sec_[kSecMovePos].ok;
        break;
    default:
        ok = ok && sec_[kSecRingOther].ok;
    }
    if (!ok)
        return why = "truncated or corrupt record fields", false;
    if (!raw_.ok)
        return why = "truncated raw bits", false;
    prev_rank_ = rank;
    --remaining_;
    return true;
}

bool RecordDecoder::skip(std::string& why)
{
    Fields f;
    return take(f, why);
}

bool RecordDecoder::apply(ReplayMesh& m, std::vector<UndoEntry>* journal, std::string& why)
{
    Fields f;
    if (!take(f, why))
        return false;
    const Vertex v(m.cells().at(f.rank));
    if (!m.is_live(v.idx))
        return why = "a record names a vertex the mesh does not have", false;
    if (remaining_ > 0)
    {
        // The next center as of now: this record may move the ranks by one,
        // which only makes the prefetch miss.
        has_ahead_ = true;
        ahead_ok_ = read(ahead_, ahead_why_);
        if (ahead_ok_)
            m.prefetch_ring(Vertex(m.cells().at(ahead_.rank)));
    }
    const bool places = f.type == RecordType::vertex_split || f.type == RecordType::move;
    const auto ring = m.ring(v, places ? ReplayMesh::RingFor::positions : ReplayMesh::RingFor::connectivity);
    m.prefetch_ring_step();
    const std::uint64_t n = ring.size();
    switch (f.type)
    {
    case RecordType::vertex_split:
    {
        if (f.code[0] > n)
            return why = "vertex split: bad left wing", false;
        const bool interior = f.code[0] < n && f.code[1] > 0;
        if (!m.split_modes())
            f.mode = m.implied_mode(v, interior); // read() stored the new vertex's residuals first either way
        int il = f.code[0] < n ? int(f.code[0]) : -1, ir = -1;
        const bool opposite = interior && f.mode == KeptVertex::mirrored && right_wing_by_opposition_;
        if (interior && f.mode == KeptVertex::mirrored)
        {
            // The left wing's rank by distance (WingsByDistance).
            il = f.code[0] < WingsByDistance::kFewRanks ? WingsByDistance::nearest(m, v, ring, f.code[0]) // one pass
                 : wings_.load(m, v, ring)                  ? wings_.at_rank(f.code[0])
                                                            : -1;
            if (il < 0)
                return why = "vertex split: bad left wing", false;
        }
        if (opposite)
        {
            // The right wing's rank by distance from the point opposite the left one.
            const std::uint64_t rank = f.code[1] - 1;
            ir = rank < WingsByDistance::kFewRanks ? WingsByDistance::opposite(m, v, ring, il, rank) // one pass
                 : wings_.load_opposite(m, v, ring, il) ? wings_.at_rank(rank)
                                                         : -1;
            if (ir < 0)
                return why = "vertex split: bad right wing", false;
        }
        else if (interior)
        {
            const std::int64_t off = unzigzag(f.code[1] - 1) + std::int64_t(n / 2);
            if (off < 1 || off >= std::int64_t(n))
                return why = "vertex split: bad right wing", false;
            ir = int((std::uint64_t(il) + std::uint64_t(off)) % n);
        }
        else if (il < 0)
        {
            if (f.code[1] >= n)
                return why = "vertex split: bad right wing", false;
            ir = int(f.code[1]);
        }
        if (!interior && !m.mesh().is_boundary(v))
            return why = "vertex split: a boundary side on an interior vertex", false;
        m.prefetch_ring_step();
        VertexPos pn, pk;
        const VertexPos now = m.position(v);
        const FanPlane plane = m.fan_plane();
        ReplayMesh::ShareStep step;
        auto new_vertex = [&](const VertexPos& kept_at) {
            return m.from_residuals(m.predict_new(il, ir, f.mode, kept_at, step), f.res, plane, kept_at, pn);
        };
        bool ok = true;
        switch (f.mode)
        {
        case KeptVertex::stays:
            pk = now;
            ok = new_vertex(pk);
            break;
        case KeptVertex::shifted: // kept first (its prediction does not use the new vertex)
            ok = m.from_residuals(m.predict_kept(v, pn, f.mode, plane, il, ir), f.res + 3, plane, now, pk) &&
                 new_vertex(pk);
            break;
        case KeptVertex::mirrored:
            ok = new_vertex(now);
            m.prefetch_ring_step();
            ok = ok && m.from_residuals(m.predict_kept(v, pn, f.mode, plane, il, ir), f.res + 3,
                                        m.kept_plane(plane, f.mode), now, pk);
            break;
        }
        m.prefetch_ring_step();
        if (!ok)
            return why = "vertex split: position out of range", false;
        try
        {
            m.split(v, il, ir, pn, pk, step, journal);
        }
        catch (const InvalidArgument& e)
        {
            return why = std::string("vertex split: ") + e.what(), false;
        }
        m.prefetch_ring_step();
        return true;
    }
    case RecordType::edge_collapse:
    {
        if (f.code[0] >= n || !m.mesh().is_collapse_ok(ring[f.code[0]]))
            return why = "collapse does not fit the mesh", false;
        m.collapse(ring[f.code[0]], journal);
        return true;
    }
    case RecordType::flip:
    {
        if (f.code[0] >= n || !m.mesh().is_flip_ok(SurfaceMesh::edge(ring[f.code[0]])))
            return why = "flip does not fit the mesh", false;
        m.flip(SurfaceMesh::edge(ring[f.code[0]]), journal);
        return true;
    }
    case RecordType::move:
    {
        VertexPos p;
        const VertexPos now = m.position(v);
        if (!m.from_residuals(now, f.res, m.fan_plane(), now, p))
            return why = "move: position out of range", false;
        m.move(v, p, journal);
        return true;
    }
    }
    return why = "unknown record type", false;
}

bool RecordDecoder::consumed_exactly() const
{
    for (const ByteCursor& c : sec_)
        if (!c.at_end())
            return false;
    return true; // the raw bits end with up to 7 bits of padding
}

} // namespace meshres::stream::detail
