#include "nurbs_atlas/pack.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>

#include "nurbs_atlas/run_context.h"
#include "nurbs_atlas/seams.h"
#include "polygon.h"

namespace nurbs_atlas {

namespace {

Eigen::Vector2d turn(const Eigen::Vector2d& p, int q) {
    switch (q & 3) {
        case 1: return {-p.y(), p.x()};
        case 2: return {-p.x(), -p.y()};
        case 3: return {p.y(), -p.x()};
        default: return p;
    }
}

/// The indices 0..n-1 by `key(k)`, largest first (ties keep their order).
template <class Key>
std::vector<int> largestFirst(int n, const Key& key) {
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key(a) > key(b); });
    return order;
}

struct Item {
    Eigen::Vector2d lo, hi;  // box after the turn
    double area = 0.0;
};

/// Shelf packing of boxes (with gaps) into rows of at most `width`; returns positions.
struct Shelves {
    std::vector<Eigen::Vector2d> at;
    double width = 0.0, height = 0.0;
};

Shelves shelves(const std::vector<Eigen::Vector2d>& size, const std::vector<int>& order, double width, double gap) {
    Shelves s;
    s.at.assign(size.size(), Eigen::Vector2d::Zero());
    double x = gap, y = gap, rowH = 0.0;
    for (int k : order) {
        if (x > gap && x + size[k].x() + gap > width) {
            y += rowH + gap;
            x = gap;
            rowH = 0.0;
        }
        s.at[k] = {x, y};
        x += size[k].x() + gap;
        rowH = std::max(rowH, size[k].y());
        s.width = std::max(s.width, x);
    }
    s.height = y + rowH + gap;
    return s;
}

/// Column profiles of a turned chart on a raster of `cell`: per column the lowest and
/// highest occupied cell (from the outline: in a column, the extremes lie on it).
struct Profile {
    int x0 = 0, width = 0;  // first column (relative to the chart's box) and count
    std::vector<int> bottom, top;
};

Profile profileOf(const ChartOutline& outline, int q, const Eigen::Vector2d& lo, double cell, int margin) {
    Profile pr;
    double maxX = 0.0;
    for (const auto& loop : outline.loops)
        for (const auto& p : loop) maxX = std::max(maxX, turn(p, q).x() - lo.x());
    // A chart wider than any raster (or not finite) is only measured: it cannot be placed.
    const double colsReal = std::ceil(maxX / cell) + 1.0;
    if (!(colsReal < 1e7)) {
        pr.x0 = -margin;
        pr.width = 1 << 30;
        return pr;
    }
    const int cols = std::max(1, static_cast<int>(colsReal));
    std::vector<double> bot(cols, 1e300), top(cols, -1e300);
    auto mark = [&](int c, double y) {
        c = std::clamp(c, 0, cols - 1);
        bot[c] = std::min(bot[c], y);
        top[c] = std::max(top[c], y);
    };
    for (const auto& loop : outline.loops) {
        const std::size_t n = loop.size();
        for (std::size_t i = 0; i < n; ++i) {
            Eigen::Vector2d a = turn(loop[i], q) - lo, b = turn(loop[(i + 1) % n], q) - lo;
            if (a.x() > b.x()) std::swap(a, b);
            // A segment's extremes in a column lie where it enters and leaves it: one
            // step per column crossed (regression: stepping by length hung on a tall
            // chart — a fuzzed model — for minutes).
            const int c0 = static_cast<int>(std::floor(a.x() / cell)), c1 = static_cast<int>(std::floor(b.x() / cell));
            mark(c0, a.y());
            mark(c1, b.y());
            for (int c = std::max(c0, -1) + 1; c <= std::min(c1, cols); ++c) {
                const double x = c * cell;
                const double y = b.x() > a.x() ? a.y() + (b.y() - a.y()) * (x - a.x()) / (b.x() - a.x()) : a.y();
                mark(c - 1, y);
                mark(c, y);
            }
        }
    }
    // Dilate by the margin: columns widen and each column takes its neighbours' extremes.
    pr.x0 = -margin;
    pr.width = cols + 2 * margin;
    pr.bottom.assign(pr.width, 1 << 30);
    pr.top.assign(pr.width, -(1 << 30));
    for (int c = 0; c < cols; ++c) {
        if (bot[c] > top[c]) continue;
        const int b = static_cast<int>(std::floor(bot[c] / cell)) - margin;
        const int t = static_cast<int>(std::ceil(top[c] / cell)) + margin;
        for (int d = -margin; d <= margin; ++d) {
            const int k = c + margin + d;
            pr.bottom[k] = std::min(pr.bottom[k], b);
            pr.top[k] = std::max(pr.top[k], t);
        }
    }
    return pr;
}

/// Rows of raster cells as bits, 64 to a word, column c at bit c % 64 of word c / 64.
namespace bits {

void set(std::uint64_t* row, int a, int b) {
    for (int c = a; c < b;) {
        const int w = c >> 6, s = c & 63, n = std::min(64 - s, b - c);
        row[w] |= (n == 64 ? ~0ull : ((1ull << n) - 1)) << s;
        c += n;
    }
}

/// The first column at or after c whose bit is `value`, or `count` × 64.
int next(const std::uint64_t* row, int count, int c, bool value) {
    for (int w = c >> 6; w < count; ++w) {
        std::uint64_t x = value ? row[w] : ~row[w];
        if (w == c >> 6) x &= ~0ull << (c & 63);
        if (x) return 64 * w + __builtin_ctzll(x);
    }
    return 64 * count;
}

/// row |= row shifted by `s` columns towards higher ones.
void spreadRight(std::uint64_t* row, int count, int s) {
    const int ws = s >> 6, bs = s & 63;
    for (int w = count - 1; w >= ws; --w) {
        std::uint64_t v = row[w - ws] << bs;
        if (bs && w - ws > 0) v |= row[w - ws - 1] >> (64 - bs);
        row[w] |= v;
    }
}

}  // namespace bits

/// A chart rasterised: per row (from the bottom of its turned box, dilated by the
/// margin) the occupied cell spans [a, b), sorted and apart.
struct Mask {
    int width = 0, height = 0;
    std::vector<std::pair<int, int>> spans;  ///< row r's: from start[r] to start[r + 1]
    std::vector<int> start = {0};
    std::vector<int> widest;  ///< per row, the longest span
    std::vector<int> widestFirst;  ///< the rows, longest span first
    /// The rows in the order that halves the gaps between those before (0, h/2, h/4, 3h/4, …):
    /// rows far apart meet different parts of the canvas, so a misfit shows soonest.
    std::vector<int> spread;

    struct Row {
        const std::pair<int, int>*first, *last;
        const std::pair<int, int>* begin() const { return first; }
        const std::pair<int, int>* end() const { return last; }
    };
    Row row(int r) const { return {spans.data() + start[r], spans.data() + start[r + 1]}; }
    /// Closes the row whose spans were appended since the last.
    void endRow() {
        int most = 0;
        for (std::size_t k = start.back(); k < spans.size(); ++k) most = std::max(most, spans[k].second - spans[k].first);
        widest.push_back(most);
        start.push_back(static_cast<int>(spans.size()));
    }
};

/// A chart's cells on a raster of `cell` from the corner of its turned box, before any
/// margin: `words` per row, h rows of w cells (and one more, where an edge's span ends).
struct Raster {
    int w = 0, h = 0, words = 0;
    std::vector<std::uint64_t> bits;
};

Raster rasterOf(const ChartOutline& outline, int q, const Eigen::Vector2d& lo, double cell) {
    // The outline in cell units from the box's corner.
    std::vector<std::vector<Eigen::Vector2d>> loops(outline.loops.size());
    double maxX = 0.0, maxY = 0.0;
    for (std::size_t L = 0; L < loops.size(); ++L) {
        loops[L].reserve(outline.loops[L].size());
        for (const auto& p : outline.loops[L]) {
            const Eigen::Vector2d t = (turn(p, q) - lo) / cell;
            maxX = std::max(maxX, t.x());
            maxY = std::max(maxY, t.y());
            loops[L].push_back(t);
        }
    }
    Raster out;
    const int w = out.w = std::max(1, static_cast<int>(std::ceil(maxX)));
    const int h = out.h = std::max(1, static_cast<int>(std::ceil(maxY)));
    const int cols = w + 2, words = out.words = (cols + 63) / 64;
    out.bits.assign(static_cast<std::size_t>(h) * words, 0);
    auto cover = [&](int r, double a, double b) {
        bits::set(out.bits.data() + static_cast<std::size_t>(r) * words, std::max(static_cast<int>(std::floor(a)), 0),
                  std::min(static_cast<int>(std::ceil(b)), cols));
    };
    // Every edge covers the cells of its pieces in each row band it crosses (and the cell
    // past its right end): with the scanlines below this is conservative — a part of the
    // chart that no scanline crosses lies between two of them, and its own edges then cover
    // it. The scanlines cross each cell row at three heights (so thin parts are kept); their
    // crossings are gathered per edge over the rows it spans, keyed by row and height: linear
    // in edges plus crossings.
    const double heights[3] = {0.05, 0.5, 0.95};
    std::vector<std::pair<int, double>> crossings;
    for (const auto& loop : loops)
        for (std::size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
            const Eigen::Vector2d& a = loop[j];
            const Eigen::Vector2d& b = loop[i];
            const int r0 = std::clamp(static_cast<int>(std::floor(std::min(a.y(), b.y()))), 0, h - 1);
            const int r1 = std::clamp(static_cast<int>(std::floor(std::max(a.y(), b.y()))), 0, h - 1);
            for (int r = r0; r <= r1; ++r)
                for (int f = 0; f < 3; ++f) {
                    const double y = r + heights[f];
                    if ((b.y() > y) != (a.y() > y))
                        crossings.emplace_back(3 * r + f, b.x() + (y - b.y()) / (a.y() - b.y()) * (a.x() - b.x()));
                }
            if (r0 == r1) {  // within one band
                cover(r0, std::min(a.x(), b.x()), std::max(a.x(), b.x()) + 1);
                continue;
            }
            for (int r = r0; r <= r1; ++r) {  // clipped to each band
                const double ta = std::clamp((r - a.y()) / (b.y() - a.y()), 0.0, 1.0);
                const double tb = std::clamp((r + 1 - a.y()) / (b.y() - a.y()), 0.0, 1.0);
                const double xa = a.x() + (b.x() - a.x()) * ta, xb = a.x() + (b.x() - a.x()) * tb;
                cover(r, std::min(xa, xb), std::max(xa, xb) + 1);
            }
        }
    // Each scanline's crossings in order (bucketed by scanline, each bucket sorted), inside
    // between pairs.
    std::vector<int> first(3 * h + 1, 0);
    for (const auto& c : crossings) ++first[c.first + 1];
    for (int k = 0; k < 3 * h; ++k) first[k + 1] += first[k];
    std::vector<double> xs(crossings.size());
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (const auto& c : crossings) xs[fill[c.first]++] = c.second;
    for (int k = 0; k < 3 * h; ++k) {
        std::sort(xs.begin() + first[k], xs.begin() + first[k + 1]);
        for (int i = first[k]; i + 1 < first[k + 1]; i += 2) cover(k / 3, xs[i], xs[i + 1]);
    }
    return out;
}

/// The raster dilated by `margin` cells: each row takes its 2·margin neighbours below (the
/// mask's rows start `margin` below the box), and each span reaches 2·margin cells further
/// right.
Mask maskOf(const Raster& raw, int margin) {
    Mask m;
    m.width = raw.w + 2 * margin;
    m.height = raw.h + 2 * margin;
    const int cols = raw.w + 2 + 2 * margin, words = (cols + 63) / 64;
    std::vector<std::uint64_t> row(words);
    m.spans.reserve(2 * static_cast<std::size_t>(m.height));
    m.start.reserve(m.height + 1);
    m.widest.reserve(m.height);
    for (int r = 0; r < m.height; ++r) {
        std::fill(row.begin(), row.end(), 0);
        for (int src = std::max(0, r - 2 * margin); src <= std::min(r, raw.h - 1); ++src)
            for (int k = 0; k < raw.words; ++k) row[k] |= raw.bits[static_cast<std::size_t>(src) * raw.words + k];
        for (int covered = 1; covered < 2 * margin + 1;) {
            const int s = std::min(covered, 2 * margin + 1 - covered);
            bits::spreadRight(row.data(), words, s);
            covered += s;
        }
        for (int c = bits::next(row.data(), words, 0, true); c < cols; c = bits::next(row.data(), words, c, true)) {
            const int end = std::min(cols, bits::next(row.data(), words, c, false));
            m.spans.emplace_back(c, end);
            c = end;
        }
        m.endRow();
    }
    m.widestFirst = largestFirst(m.height, [&](int r) { return m.widest[r]; });
    int levels = 0;
    while ((1 << levels) < m.height) ++levels;
    m.spread.reserve(m.height);
    for (int i = 0; i < (1 << levels); ++i) {
        int r = 0;  // i with its `levels` bits reversed
        for (int b = 0; b < levels; ++b)
            if (i >> b & 1) r |= 1 << (levels - 1 - b);
        if (r < m.height) m.spread.push_back(r);
    }
    return m;
}

/// Occupied cells of a raster, a bit per cell. Each row keeps a sparse table: at level k the
/// bit of column c is set where any of the 2^k cells from c on is occupied. A span [a, b)
/// of a mask at column x then meets an occupied cell exactly where level ⌊log2(b − a)⌋ has
/// a bit at x + a or at x + b − 2^k (the two runs of 2^k cover the span), so whether a mask
/// fits is tested for 64 columns at once with two word reads per span and row. Written
/// here rather than taken from a library: the test is the packer's inner loop and needs this
/// one layout.
struct Canvas {
    explicit Canvas(int w, int h = std::numeric_limits<int>::max())
        : width(w), height(h), words((w + 127) / 64 + 1), levels(floorLog2(std::max(1, w)) + 1) {}
    int width;
    int height;  ///< rows a mask may reach (the top of the atlas where it is fixed)

    /// A necessary condition for the mask at row y, cheap to test: its rows with the longest
    /// spans (kWideRows of them) have free runs as long. Skips the rows a filling canvas has
    /// closed; testing every row would cost the mask's height where the answer is yes.
    bool mayFit(const Mask& m, int y) const {
        constexpr int kWideRows = 4;
        const int n = std::min(m.height, kWideRows);
        for (int i = 0; i < n; ++i) {
            const int r = m.widestFirst[i];
            const int yr = y + r;
            if (yr < rowCount() && freeRun_[yr] < m.widest[r]) return false;
        }
        return true;
    }
    /// Bottom-left: the lowest top (then the leftmost column) at which `m` fits. When it beats
    /// `key` (top row × (width + 1) + column of the best so far; -1 for none), updates key,
    /// x and y and returns true. Rows that cannot beat `key` are not searched.
    bool improve(const Mask& m, long& key, int& x, int& y) {
        if (m.width > width) return false;
        int hot = 0;
        for (int row = 0;; ++row) {
            if (row + m.height > height) return false;
            if (key >= 0 && static_cast<long>(row + m.height) * (width + 1) > key) return false;
            if (!mayFit(m, row)) continue;
            const int column = leftmostFit(m, row, hot);
            if (column < 0) continue;
            const long k = static_cast<long>(row + m.height) * (width + 1) + column;
            if (key >= 0 && k >= key) return false;
            key = k;
            x = column;
            y = row;
            return true;
        }
    }
    /// Marks the cells [x0, x1) × [y0, y1) occupied.
    void block(int x0, int x1, int y0, int y1) {
        Mask m;
        m.width = x1 - x0;
        m.height = y1 - y0;
        for (int r = 0; r < m.height; ++r) {
            m.spans.emplace_back(0, m.width);
            m.endRow();
        }
        place(m, x0, y0);
    }
    void place(const Mask& m, int x, int y) {
        for (int r = 0; r < m.height; ++r) {
            const int yr = y + r;
            grow(yr);
            std::uint64_t* occ = level(yr, 0);
            int lo = width, hi = 0;  // the columns changed
            for (const auto& sp : m.row(r)) {
                const int a = std::max(0, x + sp.first), b = std::min(width, x + sp.second);
                if (a >= b) continue;
                bits::set(occ, a, b);
                lo = std::min(lo, a);
                hi = std::max(hi, b);
            }
            if (lo >= hi) continue;
            // Level k at column c covers c … c + 2^k − 1: only the columns from lo − 2^k + 1
            // to hi change.
            for (int k = 1; k < levels; ++k) {
                const std::uint64_t* below = level(yr, k - 1);
                std::uint64_t* to = level(yr, k);
                const int shift = 1 << (k - 1);
                const int w0 = std::max(0, lo - 2 * shift + 1) >> 6, w1 = std::min(words - 1, (hi - 1) >> 6);
                for (int w = w0; w <= w1; ++w) to[w] = below[w] | bitsAt(below, 64 * w + shift, words);
            }
            freeRun_[yr] = longestFreeRun(occ);
        }
    }

private:
    static int floorLog2(int v) { return 31 - __builtin_clz(static_cast<unsigned>(v)); }
    /// The 64 bits of a row from column `at` on (reads past `count` words are zero).
    static std::uint64_t bitsAt(const std::uint64_t* row, int at, int count) {
        const int w = at >> 6, s = at & 63;
        if (w >= count) return 0;
        const std::uint64_t lo = row[w] >> s;
        return s == 0 || w + 1 >= count ? lo : lo | (row[w + 1] << (64 - s));
    }
    int rowCount() const { return static_cast<int>(freeRun_.size()); }
    std::uint64_t* level(int y, int k) { return bits_.data() + (static_cast<std::size_t>(y) * levels + k) * words; }
    const std::uint64_t* level(int y, int k) const {
        return bits_.data() + (static_cast<std::size_t>(y) * levels + k) * words;
    }
    void grow(int y) {
        if (y < rowCount()) return;
        freeRun_.resize(y + 1, width);
        bits_.resize(static_cast<std::size_t>(y + 1) * levels * words, 0);
    }
    int longestFreeRun(const std::uint64_t* occ) const {
        int best = 0;
        for (int c = 0; c < width;) {
            const int taken = std::min(width, bits::next(occ, words, c, true));
            best = std::max(best, taken - c);
            if (taken >= width) break;
            c = bits::next(occ, words, taken, false);
        }
        return best;
    }
    /// The leftmost column at which `m` fits at row y, or -1. The mask's rows are tested in
    /// turn on the set of columns still open, each removing those where one of its spans
    /// meets an occupied cell; it stops when none is left. `hot`: the row that closed the last
    /// set (tested first, it most often closes the next), then the rows far apart first
    /// (Mask::spread).
    int leftmostFit(const Mask& m, int y, int& hot) {
        const int positions = width - m.width + 1, fw = (positions + 63) / 64;
        open_.assign(fw, ~0ull);
        if (positions % 64) open_[fw - 1] = (1ull << (positions % 64)) - 1;
        int lo = 0, hi = fw - 1;  // the words with open columns lie between
        // The 64 bits from column 64·w + s on of a row already offset to a span's first word
        // (s < 64; the columns read lie inside the row's words, as x + b ≤ width + 1).
        auto read = [](const std::uint64_t* row, int w, int s) {
            return (row[w] >> s) | ((row[w + 1] << 1) << (63 - s));
        };
        auto closes = [&](int r) {
            const int yr = y + r;
            if (yr >= rowCount()) return false;  // an empty row
            for (const auto& [a, b] : m.row(r)) {
                if (b <= a) continue;
                const int k = floorLog2(b - a), tail = b - (1 << k);
                const std::uint64_t* runs = level(yr, k);
                const std::uint64_t* ra = runs + (a >> 6);
                const std::uint64_t* rt = runs + (tail >> 6);
                const int sa = a & 63, st = tail & 63;
                for (int w = lo; w <= hi; ++w)
                    if (open_[w]) open_[w] &= ~(read(ra, w, sa) | read(rt, w, st));
                while (lo <= hi && !open_[lo]) ++lo;
                while (hi >= lo && !open_[hi]) --hi;
                if (lo > hi) return true;
            }
            return false;
        };
        if (hot < m.height && closes(hot)) return -1;
        for (int r : m.spread)
            if (r != hot && closes(r)) {
                hot = r;
                return -1;
            }
        return lo <= hi ? 64 * lo + __builtin_ctzll(open_[lo]) : -1;
    }

    int words;   ///< per row and level: the width and room for the reads past it
    int levels;  ///< of the sparse table: 1 + ⌊log2 width⌋
    std::vector<std::uint64_t> bits_;  ///< by row, level, word
    std::vector<int> freeRun_;  ///< per row, the longest free run of cells (rows past the end: all free)
    std::vector<std::uint64_t> open_;  ///< leftmostFit's columns still open
};

}  // namespace

Eigen::Vector2d packedPoint(const PackResult& r, int chart, const Eigen::Vector2d& p) {
    const PackedChart& c = r.charts[chart];
    const Eigen::Vector2d x = c.angle == 0.0 ? p : turned(p, std::cos(c.angle), std::sin(c.angle));
    return (r.scale * (turn(x, c.quarterTurns) + c.offset)).cwiseQuotient(r.extent);
}

Eigen::Vector2d textureExtent(int width, int height) {
    const double w = std::max(1, width), h = std::max(1, height), m = std::max(w, h);
    return {w / m, h / m};
}

namespace {

/// The atlas side (the image's longer side, in chart units) a box of size (w, h) needs.
double sideFor(const Eigen::Vector2d& size, const Eigen::Vector2d& extent) {
    return std::max(size.x() / extent.x(), size.y() / extent.y());
}

}  // namespace

/// The box of a chart turned by q quarter turns.
detail::Box2 turnedBox(const ChartOutline& chart, int q) {
    detail::Box2 b;
    for (const auto& loop : chart.loops)
        for (const auto& p : loop) b.add(turn(p, q));
    return b;
}

/// The box of a chart whose box is `b`, turned by q quarter turns (the same as turnedBox of
/// the turned chart: negation is exact).
detail::Box2 quarterBox(const detail::Box2& b, int q) {
    detail::Box2 out;
    switch (q & 3) {
        case 1: out.lo = {-b.hi.y(), b.lo.x()}, out.hi = {-b.lo.y(), b.hi.x()}; break;
        case 2: out.lo = -b.hi, out.hi = -b.lo; break;
        case 3: out.lo = {b.lo.y(), -b.hi.x()}, out.hi = {b.hi.y(), -b.lo.x()}; break;
        default: out = b;
    }
    return out;
}

/// The least side of the texture's rectangle (`shape`) that holds a chart whose box is `b`, at
/// the best of its `turns` quarter turns.
double leastSide(const detail::Box2& b, int turns, const Eigen::Vector2d& shape) {
    double least = 1e300;
    for (int q = 0; q < turns; ++q) {
        const detail::Box2 t = quarterBox(b, q);
        least = std::min(least, sideFor(t.hi - t.lo, shape));
    }
    return least;
}

/// The box of a chart as placed, before its offset: turned by its angle, then its quarter turns.
detail::Box2 placedBox(const ChartOutline& chart, const PackedChart& c) {
    if (c.angle == 0.0) return turnedBox(chart, c.quarterTurns);
    const double co = std::cos(c.angle), si = std::sin(c.angle);
    detail::Box2 b;
    for (const auto& loop : chart.loops)
        for (const auto& p : loop) b.add(turn(turned(p, co, si), c.quarterTurns));
    return b;
}

/// The best raster packing so far: a placement is offered with the raster's margin in
/// cells; it is kept when its atlas side (half a margin around; the longer side of the
/// texture's rectangle, `extent`) is the smallest yet and that margin is still the
/// requested fraction of the side.
struct RasterBest {
    explicit RasterBest(const Eigen::Vector2d& e) : extent(e) {}
    Eigen::Vector2d extent;
    double side = 1e300;
    bool tall = false;  ///< its charts span less across than up (the rectangle's height sets its side)
    std::vector<PackedChart> charts;

    /// `boxes`: the charts' placedBox.
    void offer(const std::vector<detail::Box2>& boxes, const std::vector<PackedChart>& placed, int margin,
               double cell, double marginFraction, bool wantMargin) {
        detail::Box2 used;
        for (std::size_t k = 0; k < boxes.size(); ++k) {
            used.add(boxes[k].lo + placed[k].offset);
            used.add(boxes[k].hi + placed[k].offset);
        }
        const double pad = 0.5 * margin * cell;
        const Eigen::Vector2d size = used.hi - used.lo;
        const double s = sideFor(size + Eigen::Vector2d::Constant(2 * pad), extent);
        // The margin is a fixed number of cells: it must still be the margin of the final
        // side, or this candidate is too tall for it.
        if (wantMargin && margin * cell < marginFraction * s * (1 - 1e-12)) return;
        if (s < side) {
            side = s;
            tall = size.y() / extent.y() > 1.02 * size.x() / extent.x();
            charts = placed;
            for (auto& c : charts) c.offset += Eigen::Vector2d::Constant(pad) - used.lo;
        }
    }
};

/// Where the tightest packing so far is taller than its rectangle (a long chart sets its
/// side), the rectangle leaves a strip empty beside it: the raster is widened to that side,
/// and a little less, so the other charts spread into it (`attempt` takes an atlas side).
template <class Attempt>
void fillRectangle(const RasterBest& best, const Attempt& attempt) {
    for (int round = 0; round < 2 && !best.charts.empty() && best.tall; ++round) {
        const double side = best.side;
        for (double f : {1.0, 0.95, 0.9}) attempt(f * side);
        if (!(best.side < side)) break;
    }
}

/// Scales placed charts of atlas side `side` into the unit square of (u,v) (the texture's
/// rectangle `extent` stretched onto it).
PackResult finishPacking(const std::vector<ChartOutline>& outlines, std::vector<PackedChart> placed, double side,
                         double total, const Eigen::Vector2d& extent) {
    PackResult r;
    r.charts = std::move(placed);
    r.scale = 1.0 / std::max(side, 1e-300);
    r.extent = extent;
    for (std::size_t k = 0; k < outlines.size(); ++k) {
        const detail::Box2 b = placedBox(outlines[k], r.charts[k]);
        r.charts[k].lo = (r.scale * (b.lo + r.charts[k].offset)).cwiseQuotient(extent);
        r.charts[k].hi = (r.scale * (b.hi + r.charts[k].offset)).cwiseQuotient(extent);
    }
    r.efficiency = total * r.scale * r.scale / extent.prod();
    return r;
}

/// The margin as a fraction of the texture's longer side.
double marginFractionOf(const PackOptions& o) {
    return static_cast<double>(o.marginPixels) / std::max({1, o.textureWidth, o.textureHeight});
}

/// The margin in cells of a raster `res` cells across the texture's longer side: a fifth more than its
/// pixels and at least one cell, so that rounding to cells never brings charts closer.
int marginCells(const PackOptions& o, int res) {
    return o.marginPixels > 0 ? std::max(1, static_cast<int>(std::ceil(marginFractionOf(o) * res * 1.2))) : 0;
}

/// A chart's outline at each free angle the packer may give it (view v turned by
/// v · step; view 0 is the chart as it is).
struct ChartViews {
    std::vector<ChartOutline> outlines;
    std::vector<detail::Box2> box;  ///< per view, its box
    double step = 0.0;
    void add(ChartOutline o) {
        box.push_back(turnedBox(o, 0));
        outlines.push_back(std::move(o));
    }
    detail::Box2 boxOf(int v, int q) const { return quarterBox(box[v], q); }
};

/// A chart's masks at one cell size, made when first asked for: per view (its outline turned
/// by a free angle, ChartViews) and quarter turn, with a margin (to test) or without (to
/// place), all of a view and turn from one raster.
struct ChartMasks {
    std::vector<std::unique_ptr<Raster>> raw;
    std::vector<std::pair<int, std::vector<std::unique_ptr<Mask>>>> byMargin;
    const Mask& get(const ChartViews& views, int v, int q, double cell, int margin) {
        const std::size_t at = 4 * static_cast<std::size_t>(v) + q;
        auto it = std::find_if(byMargin.begin(), byMargin.end(), [&](const auto& e) { return e.first == margin; });
        if (it == byMargin.end()) {
            byMargin.emplace_back();
            byMargin.back().first = margin;
            it = byMargin.end() - 1;
        }
        std::vector<std::unique_ptr<Mask>>& slots = it->second;
        if (slots.size() <= at) slots.resize(at + 1);
        if (!slots[at]) {
            if (raw.size() <= at) raw.resize(at + 1);
            if (!raw[at]) raw[at] = std::make_unique<Raster>(rasterOf(views.outlines[v], q, views.boxOf(v, q).lo, cell));
            slots[at] = std::make_unique<Mask>(maskOf(*raw[at], margin));
        }
        return *slots[at];
    }
};

/// Places a chart where it ends lowest (then leftmost) in the free cells of `canvas`, at the
/// best of its views and `turns` quarter turns: tested with its margin against the charts
/// as placed, and placed itself without it, so that neighbours keep one margin apart (not
/// two). Sets its angle, turn and offset and the raster cell of its turned box's corner;
/// false where it fits nowhere. `masks`: the chart's at this cell size, made here where
/// missing.
bool placeLowest(Canvas& canvas, const ChartViews& views, int turns, double cell, int margin, ChartMasks& masks,
                 PackedChart& out, detail::Box2& box, int& cellX, int& cellY) {
    long bestKey = -1;
    int bx = 0, by = 0, bq = 0, bv = 0;
    for (int v = 0; v < static_cast<int>(views.outlines.size()); ++v)
        for (int q = 0; q < turns; ++q)
            if (canvas.improve(masks.get(views, v, q, cell, margin), bestKey, bx, by)) {
                bq = q;
                bv = v;
            }
    if (bestKey < 0) return false;
    box = views.boxOf(bv, bq);
    cellX = bx + margin;
    cellY = by + margin;
    canvas.place(masks.get(views, bv, bq, cell, 0), cellX, cellY);
    out.quarterTurns = bq;
    out.angle = bv * views.step;
    out.offset = Eigen::Vector2d(cellX * cell, cellY * cell) - box.lo;
    return true;
}

/// Bottom-left placement anywhere in the free cells of a raster (charts largest first):
/// a chart may sit in the hole under another's overhang, which the horizon cannot reach.
PackResult packFree(const std::vector<ChartOutline>& charts, const PackOptions& options,
                    const std::vector<double>& area, double total, const RunContext* context) {
    const int n = static_cast<int>(charts.size());
    const double marginFraction = marginFractionOf(options);
    const Eigen::Vector2d extent = textureExtent(options);
    const int res = std::max(64, options.resolution);
    const int turns = options.allowRotation ? 4 : 1;
    // Two orders, the tighter kept: largest area first, and largest box first, which places
    // rings and long strips before the small charts that fit their holes and the gaps beside them.
    std::vector<detail::Box2> box0(n);
    std::vector<double> boxArea(n);
    for (int k = 0; k < n; ++k) {
        box0[k] = turnedBox(charts[k], 0);
        boxArea[k] = (box0[k].hi - box0[k].lo).prod();
    }
    std::vector<std::vector<int>> orders = {largestFirst(n, [&](int k) { return area[k]; }),
                                            largestFirst(n, [&](int k) { return boxArea[k]; })};
    if (orders[1] == orders[0]) orders.pop_back();
    const double side0 = std::sqrt(total / (0.65 * extent.prod()));
    // No width is narrower than what the widest chart needs at its best quarter turn, with
    // its margin (a long strip turned along the diagonal sets the side by itself): a width
    // below it is tried at it instead.
    double least = 0.0;
    for (int k = 0; k < n; ++k) least = std::max(least, leastSide(box0[k], turns, extent));
    const double narrowest = least * (1 + 2 * marginFraction) * 1.01;
    RasterBest best(extent);
    // Each of the kAngledCharts largest charts (they set the layout; the others fill its
    // gaps, where quarter turns serve) is also offered at the free angles.
    const int angles = options.allowRotation ? std::max(1, options.freeAngles) : 1;
    std::vector<ChartViews> views(n);
    std::vector<int> rank(n);
    for (int i = 0; i < n; ++i) rank[orders[0][i]] = i;
    for (int k = 0; k < n; ++k) {
        views[k].step = (M_PI / 2) / angles;
        views[k].add(charts[k]);
        for (int v = 1; v < angles && rank[k] < kAngledCharts; ++v) {
            ChartOutline o = charts[k];
            const double co = std::cos(v * views[k].step), si = std::sin(v * views[k].step);
            for (auto& l : o.loops)
                for (auto& x : l) x = turned(x, co, si);
            views[k].add(std::move(o));
        }
    }
    // Every width is tried on one raster cell (a res-th of the first guess at the side), so
    // each chart is rasterised once per quarter turn for all widths, margins and both
    // orders; the canvas is as many cells across as the width (the side's share) takes.
    const double cell0 = side0 / res;
    std::vector<ChartMasks> masks0(n);
    auto attemptOn = [&](const std::vector<int>& order, double side, double cell, int margin,
                         std::vector<ChartMasks>& masks) {
        const int cols = std::max(8, static_cast<int>(std::lround(side * extent.x() / cell)));
        // A placement is kept only where its atlas side (the highest box corner: the first
        // chart sits at the margin) beats the best so far and the margin is still its share
        // of that side (RasterBest::offer): a chart reaching past either ends the attempt.
        double bound = best.charts.empty() ? 1e300 : best.side;
        if (options.marginPixels > 0) bound = std::min(bound, margin * cell / marginFraction);
        bound *= 1 + 1e-9;
        // Rows past the bound (with a cell to spare) are not searched.
        const double rows = std::ceil(bound * extent.y() / cell) + margin + 2;
        Canvas canvas(cols, rows < 1e9 ? static_cast<int>(rows) : std::numeric_limits<int>::max());
        std::vector<PackedChart> placed(n);
        std::vector<detail::Box2> boxes(n);
        bool failed = false;
        for (int k : order) {
            if (context) context->throwIfCancelled();
            int x = 0, y = 0;
            if (!placeLowest(canvas, views[k], turns, cell, margin, masks[k], placed[k], boxes[k], x, y)) {
                failed = true;
                break;
            }
            if (sideFor(boxes[k].hi + placed[k].offset, extent) > bound) {
                failed = true;
                break;
            }
        }
        if (!failed) best.offer(boxes, placed, margin, cell, marginFraction, options.marginPixels > 0);
    };
    auto attemptIn = [&](const std::vector<int>& order, double side) {
        const int cols = std::max(8, static_cast<int>(std::lround(side * extent.x() / cell0)));
        const int margin = marginCells(options, static_cast<int>(std::lround(cols / extent.x())));
        attemptOn(order, side, cell0, margin, masks0);
    };
    std::size_t bestOrder = 0;
    for (std::size_t i = 0; i < orders.size(); ++i) {
        auto attempt = [&](double side) {
            const double before = best.side;
            attemptIn(orders[i], side);
            if (best.side < before) bestOrder = i;
        };
        // Widest first: a wide width packs near square at about the side a good packing has,
        // and with that bound the narrower (taller) widths stop at their first chart above it
        // (the narrowest first would each run to the end with no bound yet).
        double last = -1.0;
        for (double widthFactor : {1.25, 1.1, 1.0, 0.9, 0.8}) {
            const double width = std::max(side0 * widthFactor, narrowest);
            if (width != last) attempt(width);
            last = width;
        }
        fillRectangle(best, attempt);
    }
    // The margin is whole cells, a cell a res-th of the first guess at the side: rounded up,
    // neighbours may lie up to twice as far apart as the margin asks. The best order is packed
    // again on cells that make the margin a whole number of them at the best side found (at
    // most `res` of them across it), at that side and a little narrower.
    const int marginInCells = static_cast<int>(std::floor(marginFraction * res + 1e-9));
    if (!best.charts.empty() && options.marginPixels > 0 && marginInCells >= 1) {
        const double side = best.side, cell = marginFraction * side / marginInCells;
        std::vector<ChartMasks> masks(n);
        for (double f : {1.0, 0.95, 0.9}) attemptOn(orders[bestOrder], f * side, cell, marginInCells, masks);
    }
    if (best.charts.empty()) return PackResult{};  // efficiency 0: never chosen
    return finishPacking(charts, best.charts, best.side, total, extent);
}

/// UDIM tiles: free placement (as packFree) on a raster of `tiles` rectangles (the
/// texture's, `extent`), in rows of kTilesPerRow, at one scale for all. The cells on the
/// borders between tiles are occupied from the start, so no chart crosses one, and every
/// chart keeps a margin from its tile's edges; the charts fill the tiles from the bottom up
/// side by side. The tile side is the smallest (to 1 %) at which every chart finds a place.
PackResult packTiles(const std::vector<ChartOutline>& charts, const PackOptions& options, double total,
                     const RunContext* context) {
    const int n = static_cast<int>(charts.size());
    const int tiles = options.tiles;
    const int cols = std::min(tiles, kTilesPerRow), tileRows = (tiles + kTilesPerRow - 1) / kTilesPerRow;
    // Each tile holds about 1/tiles of the charts, each chart sqrt(tiles) times larger in it
    // than in one square: as many cells per chart as the single square's raster gives it.
    const int res = std::max(128, static_cast<int>(std::lround(std::max(64, options.resolution) / std::sqrt(tiles))));
    const int margin = marginCells(options, res);
    const int turns = options.allowRotation ? 4 : 1;
    // `res` cells along the texture's longer side: a tile is tileCells cells across and up,
    // fractions where the texture is not square. The border cells (those a tile's edge
    // crosses, or starts) are occupied, so every free cell lies inside one tile, and a tile
    // spans whole cells nowhere but in the square.
    const Eigen::Vector2d shape = textureExtent(options), tileCells = shape * res;
    const int width = static_cast<int>(std::floor(cols * tileCells.x() + 1e-9));
    const int height = static_cast<int>(std::floor(tileRows * tileCells.y() + 1e-9));
    auto border = [](int i, double cells) { return static_cast<int>(std::floor(i * cells + 1e-9)); };
    // No tile smaller than the largest chart (at its best quarter turn) with its margins.
    std::vector<double> extent(n, 1e300);
    double least = std::sqrt(total / (tiles * shape.prod()));
    for (int k = 0; k < n; ++k) {
        extent[k] = leastSide(turnedBox(charts[k], 0), turns, shape);
        // (the tile's shorter side binds: its cells less the margins and the border)
        least = std::max(least, extent[k] * res / std::max(1.0, res - (2 * margin + 2) / shape.minCoeff()));
    }
    // Largest first, and longest first: where a few long charts set the tile's side, the
    // small ones placed before them take the bottoms of every tile and leave them no room.
    const std::vector<std::vector<int>> orders = {largestFirst(n, [&](int k) { return charts[k].area; }),
                                                  largestFirst(n, [&](int k) { return extent[k]; })};
    std::vector<PackedChart> placed(n);
    std::vector<ChartViews> views(n);
    for (int k = 0; k < n; ++k) views[k].add(charts[k]);
    // The two orders of one side share the charts' masks at its cell size.
    double maskSide = -1.0;
    std::vector<ChartMasks> masks;
    auto attemptIn = [&](double side, const std::vector<int>& order) {
        const double cell = side / res;
        if (side != maskSide) {
            masks.clear();
            masks.resize(n);
            maskSide = side;
        }
        Canvas canvas(width, height);
        for (int c = 1; c < cols; ++c) canvas.block(border(c, tileCells.x()), border(c, tileCells.x()) + 1, 0, height);
        for (int r = 1; r < tileRows; ++r) canvas.block(0, width, border(r, tileCells.y()), border(r, tileCells.y()) + 1);
        if (const int last = tiles - (tileRows - 1) * kTilesPerRow; last < cols)
            canvas.block(border(last, tileCells.x()), width, border(tileRows - 1, tileCells.y()), height);
        for (int k : order) {
            if (context) context->throwIfCancelled();
            int x = 0, y = 0;
            detail::Box2 box;
            if (!placeLowest(canvas, views[k], turns, cell, margin, masks[k], placed[k], box, x, y)) return false;
            placed[k].tile = static_cast<int>(x / tileCells.x()) + kTilesPerRow * static_cast<int>(y / tileCells.y());
        }
        return true;
    };
    auto attempt = [&](double side) { return attemptIn(side, orders[0]) || attemptIn(side, orders[1]); };
    // Grown by 8 % until everything fits, then halved down to 1 % between the last misfit
    // and the fit; the last fitting attempt is kept.
    double fits = least, misses = 0.0;
    for (int i = 0;; ++i) {
        if (attempt(fits)) break;
        // Every chart fits a tile of `least` on its own: 60 growths (×100) fail only on an
        // outline with no size, which validation keeps out of the model.
        if (i == 60) throw std::runtime_error("packing into UDIM tiles: the charts fit no tile up to 100 times their size");
        misses = fits;
        fits *= 1.08;
    }
    if (misses == 0.0) misses = fits / 1.08;
    std::vector<PackedChart> kept = placed;
    while (fits > 1.01 * misses) {
        const double mid = 0.5 * (fits + misses);
        if (attempt(mid)) {
            fits = mid;
            kept = placed;
        } else {
            misses = mid;
        }
    }
    PackResult r = finishPacking(charts, std::move(kept), fits, total, shape);
    r.efficiency /= tiles;
    return r;
}

namespace {

/// The most charts Horizon places freely (packFree's search is quadratic in their number).
constexpr int kFreePackingCharts = 400;

/// Whether packCharts places `charts` charts by packFree, the one packer that turns charts by
/// PackOptions::freeAngles.
bool placesFreely(const PackOptions& o, int charts) {
    return o.tiles == 1 &&
           (o.method == PackMethod::Free || (o.method == PackMethod::Horizon && charts <= kFreePackingCharts));
}

}  // namespace

PackResult packCharts(const std::vector<ChartOutline>& charts, const PackOptions& options, const RunContext* context) {
    if (options.tiles < 1 || options.tiles > kMaxTiles)
        throw std::invalid_argument("pack.tiles: expected 1 to " + std::to_string(kMaxTiles) + " UDIM tiles, found " +
                                    std::to_string(options.tiles));
    if (context) context->throwIfCancelled();
    PackResult out;
    const int n = static_cast<int>(charts.size());
    out.charts.resize(n);
    if (n == 0) return out;
    std::vector<double> area(n, 0.0);
    double total = 0.0;
    for (int k = 0; k < n; ++k) {
        area[k] = charts[k].area;
        total += area[k];
    }
    if (options.tiles > 1) return packTiles(charts, options, total, context);
    if (options.method == PackMethod::Free) {
        PackResult free = packFree(charts, options, area, total, context);
        if (!free.charts.empty()) return free;
        PackOptions o = options;  // nothing fitted the raster: shelves
        o.method = PackMethod::Boxes;
        return packCharts(charts, o, context);
    }
    // Charts dropped anywhere in the free space (holes under overhangs included) pack
    // tighter than on the horizon; its search visits every raster row for each chart,
    // quadratic in their number: past kFreePackingCharts the horizon, where many small
    // charts interlock anyway. Shelves too, for a few large charts of awkward shape; the
    // tightest is kept.
    if (options.method == PackMethod::Horizon && n <= kFreePackingCharts) {
        PackResult free = packFree(charts, options, area, total, context);
        if (!free.charts.empty()) {
            PackOptions o = options;
            o.method = PackMethod::Boxes;
            PackResult boxes = packCharts(charts, o, context);
            return boxes.efficiency > free.efficiency ? boxes : free;
        }
    }
    const double marginFraction = marginFractionOf(options);
    const Eigen::Vector2d extent = textureExtent(options);
    double boxArea = 0.0;
    std::vector<detail::Box2> box0(n);
    for (int k = 0; k < n; ++k) {
        box0[k] = turnedBox(charts[k], 0);
        boxArea += (box0[k].hi - box0[k].lo).prod();
    }
    auto boxOf = [&](int k, int q) { return quarterBox(box0[k], q); };
    if (options.method == PackMethod::Boxes) {
        std::vector<Eigen::Vector2d> size(n);
        double widest = 0.0;
        for (int k = 0; k < n; ++k) {
            size[k] = box0[k].hi - box0[k].lo;
            widest = std::max(widest, size[k].x());
        }
        const std::vector<int> order = largestFirst(n, [&](int k) { return size[k].y(); });
        // The gap is marginFraction of the final side, which depends on the gap: iterate.
        const double side0 = std::sqrt(std::max(boxArea, 1e-300) / extent.prod());
        double gap = marginFraction * side0, bestSide = 1e300;
        Shelves best;
        for (int pass = 0; pass < 30; ++pass) {
            bestSide = 1e300;
            for (int f = 0; f <= 20; ++f) {
                const double width = std::max(widest + 2 * gap, side0 * extent.x() * (0.8 + 0.06 * f) + 2 * gap);
                Shelves s = shelves(size, order, width, gap);
                const double side = sideFor({s.width, s.height}, extent);
                if (side < bestSide) {
                    bestSide = side;
                    best = std::move(s);
                }
            }
            if (gap >= marginFraction * bestSide) break;
            gap = std::max(marginFraction * bestSide, gap * 1.0001);
        }
        std::vector<PackedChart> placed(n);
        for (int k = 0; k < n; ++k) placed[k].offset = best.at[k] - box0[k].lo;
        out = finishPacking(charts, std::move(placed), bestSide, total, extent);
    } else {
        // Horizon packing on a raster `res` cells across the atlas's width (first guess:
        // `width0`, the rectangle's width at a density of 0.6).
        const double width0 = std::sqrt(total / (0.6 * extent.prod())) * extent.x();
        const int res = std::max(64, options.resolution);
        RasterBest best(extent);
        const std::vector<int> order = largestFirst(n, [&](int k) { return area[k]; });
        const int turns = options.allowRotation ? 4 : 1;
        for (double widthFactor : {0.7, 0.85, 1.0, 1.15, 1.3, 1.5, 1.8}) {
            const double cell = width0 * widthFactor / res;
            const int margin = marginCells(options, static_cast<int>(std::lround(res / extent.x())));
            const int W = res;
            std::vector<int> horizon(W, 0);
            std::vector<PackedChart> placed(n);
            int height = 0;
            bool failed = false;
            for (int k : order) {
                if (context) context->throwIfCancelled();
                int bestY = 1 << 30, bestX = 0, bestQ = 0;
                Profile bestP;
                for (int q = 0; q < turns; ++q) {
                    const detail::Box2 b = boxOf(k, q);
                    Profile pr = profileOf(charts[k], q, b.lo, cell, margin);
                    if (pr.width > W) continue;
                    for (int x = 0; x + pr.width <= W; ++x) {
                        int y = 0;
                        for (int i = 0; i < pr.width; ++i)
                            if (pr.top[i] >= pr.bottom[i]) y = std::max(y, horizon[x + i] - pr.bottom[i]);
                        int topY = 0;
                        for (int i = 0; i < pr.width; ++i)
                            if (pr.top[i] >= pr.bottom[i]) topY = std::max(topY, y + pr.top[i]);
                        if (topY < bestY || (topY == bestY && x < bestX)) {
                            bestY = topY;
                            bestX = x;
                            bestQ = q;
                            bestP = pr;
                        }
                    }
                }
                if (bestY == (1 << 30)) {
                    failed = true;  // wider than the raster at this width: try a wider one
                    break;
                }
                // Drop at (bestX, y): recompute y for the chosen turn, then raise the horizon.
                int y = 0;
                for (int i = 0; i < bestP.width; ++i)
                    if (bestP.top[i] >= bestP.bottom[i]) y = std::max(y, horizon[bestX + i] - bestP.bottom[i]);
                // The horizon rises by the chart itself, without its margin (see packFree).
                const detail::Box2 b = boxOf(k, bestQ);
                const Profile own = profileOf(charts[k], bestQ, b.lo, cell, 0);
                for (int i = 0; i < own.width; ++i)
                    if (own.top[i] >= own.bottom[i] && bestX + margin + i < W)
                        horizon[bestX + margin + i] = std::max(horizon[bestX + margin + i], y + own.top[i]);
                placed[k].quarterTurns = bestQ;
                // Column 0 of the profile (after its -margin start) sits at raster column bestX.
                placed[k].offset = Eigen::Vector2d((bestX + margin) * cell, y * cell) - b.lo;
                height = std::max(height, bestY);
            }
            if (failed) continue;
            std::vector<detail::Box2> boxes(n);
            for (int k = 0; k < n; ++k) boxes[k] = placedBox(charts[k], placed[k]);
            best.offer(boxes, placed, margin, cell, marginFraction, options.marginPixels > 0);
        }
        if (best.charts.empty()) {  // cannot happen for finite charts; fall back to boxes
            PackOptions o = options;
            o.method = PackMethod::Boxes;
            return packCharts(charts, o, context);
        }
        out = finishPacking(charts, best.charts, best.side, total, extent);
    }
    if (options.method == PackMethod::Horizon) {
        PackOptions o = options;
        o.method = PackMethod::Boxes;
        PackResult boxes = packCharts(charts, o, context);
        if (boxes.efficiency > out.efficiency) return boxes;
    }
    return out;
}

StripResult packStrip(const std::vector<std::vector<ChartOutline>>& candidates, const StripOptions& options,
                      const RunContext* context) {
    StripResult out;
    const int n = static_cast<int>(candidates.size());
    out.pieces.resize(n);
    if (n == 0 || !(options.width > 0.0)) return out;
    // Pieces wider than the strip at every turn first, before any raster is made.
    double extent = 0.0;  // the largest piece's box, any turn
    for (int k = 0; k < n; ++k) {
        double narrowest = 1e300;
        for (const ChartOutline& c : candidates[k]) {
            const detail::Box2 b = turnedBox(c, 0);
            narrowest = std::min(narrowest, b.hi.x() - b.lo.x());
            extent = std::max(extent, std::max(b.hi.x() - b.lo.x(), b.hi.y() - b.lo.y()));
        }
        if (!(narrowest <= options.width)) {
            out.tooWide.push_back(k);
            out.neededWidth.push_back(narrowest);
        }
    }
    if (!out.tooWide.empty() || !std::isfinite(extent)) return out;
    // The cell: cellsAcross across the strip, but a piece at most kMaxCells long (a narrow
    // strip of long pieces would otherwise make rasters of millions of rows).
    constexpr double kMaxCells = 20000.0;
    const double cell = std::max(options.width / std::max(16, options.cellsAcross), extent / kMaxCells);
    // Masks are dilated by `margin` cells on every side, so two placed pieces are at least
    // 2·margin cells apart; the canvas reaches `margin` cells past both edges of the strip.
    const int margin = options.gap > 0.0 ? static_cast<int>(std::ceil(0.5 * options.gap / cell - 1e-9)) : 0;
    const int inside = static_cast<int>(std::floor(options.width / cell + 1e-9));
    const int columns = inside + 2 * margin;
    std::vector<std::vector<Mask>> masks(n);
    std::vector<double> area(n, 0.0);
    double total = 0.0;
    for (int k = 0; k < n; ++k) {
        for (const ChartOutline& c : candidates[k]) {
            const detail::Box2 b = turnedBox(c, 0);
            masks[k].push_back(maskOf(rasterOf(c, 0, b.lo, cell), margin));
        }
        if (!candidates[k].empty()) area[k] = candidates[k][0].area;
        total += area[k];
    }
    // Three orders, each greedy (largest area, longest side, widest at its narrowest turn
    // first); the shortest strip wins, the first of equals.
    std::vector<double> longest(n, 0.0), narrow(n, 1e300);
    for (int k = 0; k < n; ++k)
        for (const ChartOutline& c : candidates[k]) {
            const detail::Box2 b = turnedBox(c, 0);
            longest[k] = std::max({longest[k], b.hi.x() - b.lo.x(), b.hi.y() - b.lo.y()});
            narrow[k] = std::min(narrow[k], b.hi.x() - b.lo.x());
        }
    std::vector<std::vector<int>> orders;
    for (const std::vector<double>* key : {&area, &longest, &narrow})
        orders.push_back(largestFirst(n, [&](int k) { return (*key)[k]; }));
    // And the area order shuffled a little, a fixed seed: pieces of about the same size
    // change places (each swap with a later one within a window of four).
    std::uint64_t seed = 0x9e3779b97f4a7c15ull;
    for (int t = 0; t < options.shuffles; ++t) {
        std::vector<int> order = orders[0];
        for (int i = 0; i + 1 < n; ++i) {
            seed = seed * 6364136223846793005ull + 1442695040888963407ull;
            const int j = i + static_cast<int>((seed >> 33) % 4);
            if (j < n && (seed >> 20) % 2) std::swap(order[i], order[j]);
        }
        orders.push_back(std::move(order));
    }
    // No strip is shorter than its tallest piece at its best turn: a pass that reaches that
    // ends the search.
    double floor = 0.0;
    for (int k = 0; k < n; ++k) {
        double lowest = 1e300;
        for (const ChartOutline& c : candidates[k]) {
            const detail::Box2 b = turnedBox(c, 0);
            lowest = std::min(lowest, b.hi.y() - b.lo.y());
        }
        floor = std::max(floor, lowest);
    }
    StripResult best;
    for (const std::vector<int>& order : orders) {
        if (!best.pieces.empty() && best.length <= floor + cell) break;
        StripResult r;
        r.pieces.resize(n);
        Canvas canvas(columns);
        double top = 0.0;
        for (int k : order) {
            if (context) context->throwIfCancelled();
            long bestKey = -1;
            int bx = 0, by = 0, bc = 0;
            for (std::size_t c = 0; c < masks[k].size(); ++c)
                if (canvas.improve(masks[k][c], bestKey, bx, by)) bc = static_cast<int>(c);
            if (bestKey < 0) {
                // Narrower than the strip, but not on the raster: its box rounds up to one cell more.
                int cells = 1 << 30;
                for (const Mask& m : masks[k]) cells = std::min(cells, m.width - 2 * margin);
                out.tooWide.push_back(k);
                out.neededWidth.push_back(cells * cell);
                return out;
            }
            canvas.place(masks[k][bc], bx, by);
            // Mask column 0 sits `margin` cells left of the piece's box; canvas column 0 sits
            // `margin` cells left of the strip: the box starts at bx cells.
            const detail::Box2 b = turnedBox(candidates[k][bc], 0);
            r.pieces[k].candidate = bc;
            r.pieces[k].offset = Eigen::Vector2d(bx * cell, by * cell) - b.lo;
            top = std::max(top, by * cell + (b.hi.y() - b.lo.y()));
        }
        r.length = top;
        r.efficiency = top > 0.0 ? total / (options.width * top) : 0.0;
        if (best.pieces.empty() || r.length < best.length) best = std::move(r);
    }
    return best;
}

Eigen::Vector2d turned(const Eigen::Vector2d& x, double c, double s) {
    return {c * x.x() - s * x.y(), s * x.x() + c * x.y()};
}

namespace {

/// The box of `outline` turned counter-clockwise by `angle`.
detail::Box2 boxTurnedBy(const ChartOutline& outline, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    detail::Box2 b;
    for (const auto& l : outline.loops)
        for (const auto& x : l) b.add(turned(x, c, s));
    return b;
}

std::vector<ChartOutline> turnedOutlines(const std::vector<ChartOutline>& outlines, const std::vector<double>& angle) {
    std::vector<ChartOutline> out = outlines;
    for (std::size_t k = 0; k < out.size(); ++k) {
        const double c = std::cos(angle[k]), s = std::sin(angle[k]);
        for (auto& l : out[k].loops)
            for (auto& x : l) x = turned(x, c, s);
    }
    return out;
}

}  // namespace

PackResult packTurned(const std::vector<ChartOutline>& outlines, const PackOptions& po, int threads,
                      RunContext* context, std::vector<double>& angle) {
    const int nc = static_cast<int>(outlines.size());
    std::vector<std::vector<double>> turns = {std::vector<double>(nc, 0.0)};
    if (po.allowRotation) {
        std::vector<double> boxAngle(nc, 0.0);
        std::vector<Eigen::Vector2d> boxSize(nc, Eigen::Vector2d::Zero());
        parallelFor(nc, threads, context, [&](int k) {
            double bestArea = 1e300;
            for (int step = 0; step < 30; ++step) {
                const double a = step * (M_PI / 2) / 30;
                const detail::Box2 b = boxTurnedBy(outlines[k], a);
                const double area = (b.hi - b.lo).prod();
                if (area < bestArea * (1 - 1e-9)) {
                    bestArea = area;
                    boxAngle[k] = a;
                    boxSize[k] = b.hi - b.lo;
                }
            }
        });
        turns.push_back(boxAngle);
        // The side (the texture's longer) a packing of usual density needs; a strip longer
        // than 0.8 of it and narrower than 0.3 of its length goes along the diagonal: turned
        // (in steps of a degree) to where its box needs the smallest side of the texture's
        // rectangle, about 45 degrees from its smallest box for a straight strip, less where
        // the strip bends or carries flaps.
        double total = 0.0;
        for (const auto& o : outlines) total += o.area;
        const Eigen::Vector2d extent = textureExtent(po);
        const double side = std::sqrt(total / (0.65 * std::max(1, po.tiles) * extent.prod()));
        std::vector<double> diagonal = boxAngle;
        bool any = false;
        for (int k = 0; k < nc; ++k) {
            const Eigen::Vector2d& size = boxSize[k];
            if (size.maxCoeff() > 0.8 * side && size.minCoeff() < 0.3 * size.maxCoeff()) {
                double least = 1e300;
                for (int step = 0; step < 90; ++step) {
                    const double a = boxAngle[k] + step * (M_PI / 2) / 90;
                    const detail::Box2 b = boxTurnedBy(outlines[k], a);
                    const double need = sideFor(b.hi - b.lo, extent);
                    if (need < least * (1 - 1e-9)) {
                        least = need;
                        diagonal[k] = a;
                    }
                }
                any = true;
            }
        }
        if (any) turns.push_back(diagonal);
        // A chart that alone spans half the square sets much of it: turned by half a quarter
        // turn more, it leaves its corners to the others (unless the diagonal turns above
        // did just that). Among a few charts (kFewCharts), whose packings are cheap, its turn
        // decides nearly all: it is tried every 15 degrees.
        constexpr int kFewCharts = 4;
        int lead = 0;
        for (int k = 1; k < nc; ++k)
            if (boxSize[k].maxCoeff() > boxSize[lead].maxCoeff()) lead = k;
        if (nc > 0 && boxSize[lead].maxCoeff() > 0.5 * side) {
            const int steps = nc <= kFewCharts ? 6 : 2;
            for (int j = 1; j < steps; ++j) {
                std::vector<double> leadTurned = boxAngle;
                leadTurned[lead] += j * (M_PI / 2) / steps;
                if (std::find(turns.begin(), turns.end(), leadTurned) == turns.end()) turns.push_back(std::move(leadTurned));
            }
        }
    }
    // The charts at their smallest boxes once more, the largest of them free to take half a
    // quarter turn more each where it packs lower: that choice, made chart by chart, is
    // tighter on some models and looser on others, so it is one more variant (where the
    // charts are placed freely: the other packers would repeat the smallest boxes' packing).
    std::vector<PackOptions> options(turns.size(), po);
    if (po.allowRotation && po.freeAngles == 1 && placesFreely(po, nc)) {
        turns.push_back(turns[1]);
        options.push_back(po);
        options.back().freeAngles = 2;
    }
    std::vector<PackResult> packed(turns.size());
    parallelFor(static_cast<int>(turns.size()), threads, context,
                [&](int i) { packed[i] = packCharts(turnedOutlines(outlines, turns[i]), options[i], context); });
    std::size_t best = 0;
    for (std::size_t i = 1; i < packed.size(); ++i)
        if (packed[i].efficiency > packed[best].efficiency) best = i;
    angle = turns[best];
    return std::move(packed[best]);
}

std::vector<ChartOutline> chartOutlines(const std::vector<TextureSurface>& textures,
                                        const std::vector<PatchBoundary>& boundaries, const std::vector<int>& chartOf,
                                        int charts) {
    std::vector<ChartOutline> outlines(charts);
    for (std::size_t p = 0; p < textures.size(); ++p) {
        ChartOutline& o = outlines[chartOf[p]];
        double patchArea = 0.0;  // signed over the patch's loops (holes subtract), then its size
        for (const auto& loop : boundaries[p].loops) {
            std::vector<Eigen::Vector2d> l;
            l.reserve(loop.vertices.size());
            for (const auto& v : loop.vertices) l.push_back(textures[p].evaluatePoint(v.uv.x(), v.uv.y()));
            patchArea += detail::signedArea(l);
            o.loops.push_back(std::move(l));
        }
        o.area += std::abs(patchArea);
    }
    return outlines;
}

}  // namespace nurbs_atlas
