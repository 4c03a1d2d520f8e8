#include "nurbs_atlas/metrics.h"

#include "nurbs_atlas/json.h"

#include <algorithm>
#include <array>
#include <iterator>
#include <cmath>

#include "grid_eval.h"
#include "quadrature.h"

namespace nurbs_atlas {

namespace {

Histogram makeHistogram() {
    Histogram h;
    for (int k = 0; k <= 20; ++k) h.edges.push_back(1.0 + 0.05 * k);  // 1.00 … 2.00, then open
    h.edges.push_back(INFINITY);
    h.fraction.assign(h.edges.size() - 1, 0.0);
    return h;
}

void addTo(Histogram& h, double value, double weight) { h.fraction[detail::histogramBin(h, value)] += weight; }

}  // namespace

// As std::upper_bound finds the bin, but in O(1): the first bin (where a near-isometric map
// puts nearly all its samples) by one comparison, any other from the one the uniform edges of
// makeHistogram() give, moved to the exact one.
long detail::histogramBin(const Histogram& h, double value) {
    const double* const e = h.edges.data();
    const long last = static_cast<long>(h.fraction.size()) - 1;
    if (!(value < e[last])) return last;
    if (value < e[1]) return 0;
    long k = std::min(static_cast<long>((value - e[0]) / (e[1] - e[0])), last - 1);
    while (k < last && !(value < e[k + 1])) ++k;
    while (k > 0 && value < e[k]) --k;
    return k;
}

namespace {

/// |S_u × S_v|, det J_T, and the singular values Γ ≥ γ of J = J_S J_T⁻¹ in closed form: with
/// the first fundamental form (E, F, G) of J_S and adj(J_T) = [t11 −t01; −t10 t00],
/// trace(JᵀJ) = Γ² + γ² = (E (t11² + t01²) − 2F (t10 t11 + t00 t01) + G (t00² + t10²)) / det²
/// and Γγ = |S_u × S_v| / |det|. No branches, so that a loop over many nodes vectorises; a
/// zero or non-finite det gives values `addTerms` does not read.
struct StretchTerms {
    double cross, det, big, small;
};

inline StretchTerms stretchTerms(double sx, double sy, double sz, double rx, double ry, double rz, double t00,
                                 double t01, double t10, double t11) {
    const double E = sx * sx + sy * sy + sz * sz, F = sx * rx + sy * ry + sz * rz, G = rx * rx + ry * ry + rz * rz;
    const double cx = sy * rz - sz * ry, cy = sz * rx - sx * rz, cz = sx * ry - sy * rx;
    StretchTerms t;
    t.cross = std::sqrt(cx * cx + cy * cy + cz * cz);
    t.det = t00 * t11 - t01 * t10;
    const double tr = (E * (t11 * t11 + t01 * t01) - 2.0 * F * (t10 * t11 + t00 * t01) + G * (t00 * t00 + t10 * t10)) /
                      (t.det * t.det);
    const double sigma = t.cross / std::abs(t.det);
    const double disc = std::sqrt(std::max(tr * tr / 4.0 - sigma * sigma, 0.0));
    t.big = std::sqrt(tr / 2.0 + disc);
    t.small = sigma / t.big;  // Γγ = σ: no cancellation when Γ ≫ γ
    return t;
}

/// stretchTerms at n nodes: S holds S_u's x, y, z then S_v's (6 arrays of n), T the texture's
/// t00, t01, t10, t11 (4 of n); out gets cross, det, big, small (4 of n). The pointers do not
/// alias (__restrict, which GCC and Clang take in C++): the loop vectorises.
void stretchTermsGrid(std::size_t n, const double* __restrict S, const double* __restrict T, double* __restrict out) {
    for (std::size_t k = 0; k < n; ++k) {
        const StretchTerms t = stretchTerms(S[k], S[n + k], S[2 * n + k], S[3 * n + k], S[4 * n + k], S[5 * n + k], T[k],
                                            T[n + k], T[2 * n + k], T[3 * n + k]);
        out[k] = t.cross;
        out[n + k] = t.det;
        out[2 * n + k] = t.big;
        out[3 * n + k] = t.small;
    }
}

}  // namespace

void DistortionAccumulator::add(const Eigen::Matrix<double, 3, 2>& JS, const Eigen::Matrix2d& JT, double measure,
                                double orientation) {
    const StretchTerms t = stretchTerms(JS(0, 0), JS(1, 0), JS(2, 0), JS(0, 1), JS(1, 1), JS(2, 1), JT(0, 0), JT(0, 1),
                                        JT(1, 0), JT(1, 1));
    addTerms(t.cross, t.det, t.big, t.small, measure, orientation);
}

void DistortionAccumulator::addTerms(double cross, double det, double big, double small, double measure,
                                     double orientation) {
    const double area3D = cross * measure;
    if (!(area3D > 0.0) || !std::isfinite(area3D)) return;  // a pole or a zero-area triangle: no surface to map
    if (orientation * det < 0.0) ++foldovers_;
    if (!(std::abs(det) > 0.0) || !std::isfinite(det)) {
        ++degenerate_;
        samples_.push_back({INFINITY, 0.0, area3D, 0.0});
        return;
    }
    samples_.push_back({big, big > 0.0 ? small : 0.0, area3D, std::abs(det) * measure});
}

void DistortionAccumulator::merge(const DistortionAccumulator& o) {
    samples_.insert(samples_.end(), o.samples_.begin(), o.samples_.end());
    foldovers_ += o.foldovers_;
    degenerate_ += o.degenerate_;
}

DistortionMetrics DistortionAccumulator::finish() const {
    DistortionMetrics m;
    m.samples = static_cast<long>(samples_.size());
    m.foldovers = foldovers_;
    m.degenerate = degenerate_;
    m.areaHistogram = makeHistogram();
    m.angleHistogram = makeHistogram();
    double area3D = 0.0, area2D = 0.0;  // in locals: the loops below keep them in registers
    for (const Sample& s : samples_) {
        area3D += s.area3D;
        area2D += s.area2D;
    }
    m.area3D = area3D;
    m.area2D = area2D;
    if (samples_.empty() || !(m.area2D > 0.0)) {
        if (!samples_.empty()) m.l2Stretch = m.lInfStretch = m.areaMax = m.angleMax = m.areaMean = m.angleMean = INFINITY;
        return m;
    }
    const double k = std::sqrt(m.area2D / m.area3D);  // Γ_normalised = Γ · k
    double sumStretch = 0.0, sumArea = 0.0, sumAngle = 0.0, weight = 0.0, bigMax = 0.0, areaMax = 0.0, angleMax = 0.0;
    for (const Sample& s : samples_) {
        const double big = s.big * k, small = s.small * k;
        const double sigma = big * small;
        const double area = std::isfinite(sigma) && sigma > 0.0 ? std::max(sigma, 1.0 / sigma) : INFINITY;
        const double angle = small > 0.0 ? big / small : INFINITY;
        sumStretch += 0.5 * (big * big + small * small) * s.area3D;
        sumArea += area * s.area3D;
        sumAngle += angle * s.area3D;
        weight += s.area3D;
        bigMax = std::max(bigMax, big);
        areaMax = std::max(areaMax, area);
        angleMax = std::max(angleMax, angle);
        addTo(m.areaHistogram, area, s.area3D / area3D);
        addTo(m.angleHistogram, angle, s.area3D / area3D);
    }
    m.lInfStretch = bigMax;
    m.areaMax = areaMax;
    m.angleMax = angleMax;
    m.l2Stretch = std::sqrt(sumStretch / weight);
    m.areaMean = sumArea / weight;
    m.angleMean = sumAngle / weight;
    return m;
}

namespace {

/// Items grouped by key, keys ascending, each group merged in the items' order: what a stable
/// sort by key and a merge of neighbours with equal keys give, bit for bit, in one pass over
/// a table of the keys' range where that range is short (a patch's log-ratios span a few
/// octaves: some hundreds of keys for thousands of samples).
template <class T, class KeyOf, class Merge>
std::vector<T> grouped(std::vector<T> items, const KeyOf& keyOf, const Merge& merge) {
    std::vector<T> out;
    if (items.empty()) return out;
    long lo = keyOf(items[0]), hi = lo;
    for (const T& t : items) {
        lo = std::min(lo, keyOf(t));
        hi = std::max(hi, keyOf(t));
    }
    if (hi - lo > 4 * static_cast<long>(items.size()) + 1024) {
        std::stable_sort(items.begin(), items.end(), [&](const T& a, const T& b) { return keyOf(a) < keyOf(b); });
        for (const T& t : items) {
            if (!out.empty() && keyOf(out.back()) == keyOf(t)) merge(out.back(), t);
            else out.push_back(t);
        }
        return out;
    }
    std::vector<int> slot(static_cast<std::size_t>(hi - lo + 1), -1);
    std::vector<T> table;
    table.reserve(slot.size());
    for (const T& t : items) {
        int& k = slot[static_cast<std::size_t>(keyOf(t) - lo)];
        if (k < 0) {
            k = static_cast<int>(table.size());
            table.push_back(t);
        } else {
            merge(table[k], t);
        }
    }
    out.reserve(table.size());
    for (int k : slot)
        if (k >= 0) out.push_back(table[k]);
    return out;
}

}  // namespace

namespace {

// Where x lies within 1/8 octave of 1 (a near-isometric map's σ and Γ/γ nearly always do) the
// bin [2^(j/256), 2^((j+1)/256)) holding x is found in a table, and taken where x stays
// 1e-12 of itself clear of both ends — so far beyond log2's rounding (a few 1e-16) that
// floor(256 · log2 x) gives the same j.
constexpr int kOctaveReach = 32;  // the table's bins: j = −32 … 31

struct OctaveTable {
    std::array<double, 2 * kOctaveReach> lo, hi;  // bin j + kOctaveReach: its ends moved 1e-12 inwards
};

const OctaveTable kOctaves = [] {
    OctaveTable t;
    for (int j = -kOctaveReach; j < kOctaveReach; ++j) {
        t.lo[j + kOctaveReach] = std::exp2(j / 256.0) * (1.0 + 1e-12);
        t.hi[j + kOctaveReach] = std::exp2((j + 1) / 256.0) * (1.0 - 1e-12);
    }
    return t;
}();

inline long octaveKeyOf(double x) {
    // (x − 1) · 256 / ln 2 is j to first order, never below it (e^y − 1 ≥ y): the bin is the
    // guess's or one or two below it.
    const double guess = (x - 1.0) * (256.0 / M_LN2);
    if (guess > -kOctaveReach + 3 && guess < kOctaveReach) {
        const int g = static_cast<int>(std::floor(guess)) + kOctaveReach;
        for (int j = g; j >= g - 2; --j)
            if (x > kOctaves.lo[j] && x < kOctaves.hi[j]) return j - kOctaveReach;
    }
    return static_cast<long>(std::floor(256.0 * std::log2(x)));
}

/// The bins grouped outside octaveKey's table (keys below and above it, ascending) with the
/// table's own in key order between them: `fromTable(j, out)` appends table bin j if it holds any.
template <class T, class KeyOf, class FromTable>
std::vector<T> withTable(const std::vector<T>& outside, const KeyOf& keyOf, const FromTable& fromTable) {
    const auto split = std::partition_point(outside.begin(), outside.end(), [&](const T& t) { return keyOf(t) < 0; });
    std::vector<T> out(outside.begin(), split);
    for (int j = 0; j < 2 * kOctaveReach; ++j) fromTable(j, out);
    out.insert(out.end(), split, outside.end());
    return out;
}

}  // namespace

long detail::octaveKey(double x) { return octaveKeyOf(x); }

DistortionSummary::DistortionSummary(const DistortionAccumulator& acc) {
    samples_ = static_cast<long>(acc.samples_.size());
    foldovers_ = acc.foldovers_;
    degenerate_ = acc.degenerate_;
    Histogram angles = makeHistogram();
    // The bins within octaveKey's table (nearly every sample of a near-isometric map) are
    // summed in place, in the samples' order as grouped() would; the few others are collected
    // and grouped, then the two joined in key order. A sum starting from 0 is bit for bit one
    // starting from the first sample.
    // A table bin holds a sample where its area is positive (every sample's is).
    std::array<Bin, 2 * kOctaveReach> dense{};
    std::array<double, 2 * kOctaveReach> denseAngle{};
    auto inTable = [](long key) { return key >= -kOctaveReach && key < kOctaveReach; };
    auto angleKeyOf = [](const std::pair<long, double>& a) { return a.first; };
    auto binKeyOf = [](const Bin& b) { return b.key; };
    std::vector<Bin> raw;
    std::vector<std::pair<long, double>> rawAngles;
    // The sums in locals (members would go through memory on every sample, behind the tables'
    // stores), added in the samples' order.
    double area3D = 0, area2D = 0, stretch = 0, angleSum = 0, bigMax = 0, angleMax = 0;
    double sigmaMin = INFINITY, sigmaMax = 0;
    bool infinite = false;
    for (const auto& s : acc.samples_) {
        area3D += s.area3D;
        area2D += s.area2D;
        const double sigma = s.big * s.small;
        if (!(std::isfinite(sigma) && sigma > 0.0)) {
            infinite = true;
            continue;
        }
        const double angle = s.big / s.small;
        stretch += 0.5 * (s.big * s.big + s.small * s.small) * s.area3D;
        angleSum += angle * s.area3D;
        bigMax = std::max(bigMax, s.big);
        angleMax = std::max(angleMax, angle);
        addTo(angles, angle, s.area3D);
        sigmaMin = std::min(sigmaMin, sigma);
        sigmaMax = std::max(sigmaMax, sigma);
        const long key = octaveKeyOf(sigma), angleKey = octaveKeyOf(angle);
        if (inTable(key)) {
            Bin& d = dense[static_cast<std::size_t>(key + kOctaveReach)];
            d.area3D += s.area3D;
            d.sigmaArea += sigma * s.area3D;
            d.areaOverSigma += s.area3D / sigma;
        } else {
            raw.push_back({key, s.area3D, sigma * s.area3D, s.area3D / sigma});
        }
        if (inTable(angleKey)) {
            denseAngle[static_cast<std::size_t>(angleKey + kOctaveReach)] += s.area3D;
        } else {
            rawAngles.emplace_back(angleKey, s.area3D);
        }
    }
    area3D_ = area3D;
    area2D_ = area2D;
    stretch_ = stretch;
    angle_ = angleSum;
    bigMax_ = bigMax;
    angleMax_ = angleMax;
    sigmaMin_ = sigmaMin;
    sigmaMax_ = sigmaMax;
    infinite_ = infinite;
    angleWeights_ = angles.fraction;
    angleBins_ = withTable(grouped(std::move(rawAngles), angleKeyOf,
                                   [](std::pair<long, double>& into, const std::pair<long, double>& a) {
                                       into.second += a.second;
                                   }),
                           angleKeyOf, [&](int j, std::vector<std::pair<long, double>>& out) {
                               if (denseAngle[static_cast<std::size_t>(j)] > 0.0)
                                   out.emplace_back(j - kOctaveReach, denseAngle[static_cast<std::size_t>(j)]);
                           });
    bins_ = withTable(grouped(std::move(raw), binKeyOf,
                              [](Bin& into, const Bin& b) {
                                  into.area3D += b.area3D;
                                  into.sigmaArea += b.sigmaArea;
                                  into.areaOverSigma += b.areaOverSigma;
                              }),
                      binKeyOf, [&](int j, std::vector<Bin>& out) {
                          Bin d = dense[static_cast<std::size_t>(j)];
                          d.key = j - kOctaveReach;
                          if (d.area3D > 0.0) out.push_back(d);
                      });
}

void DistortionSummary::merge(const DistortionSummary& o) {
    std::vector<Bin> out;
    out.reserve(bins_.size() + o.bins_.size());
    std::size_t i = 0, j = 0;
    while (i < bins_.size() || j < o.bins_.size()) {
        if (j == o.bins_.size() || (i < bins_.size() && bins_[i].key < o.bins_[j].key)) {
            out.push_back(bins_[i++]);
        } else if (i == bins_.size() || o.bins_[j].key < bins_[i].key) {
            out.push_back(o.bins_[j++]);
        } else {
            Bin b = bins_[i++];
            b.area3D += o.bins_[j].area3D;
            b.sigmaArea += o.bins_[j].sigmaArea;
            b.areaOverSigma += o.bins_[j++].areaOverSigma;
            out.push_back(b);
        }
    }
    bins_ = std::move(out);
    std::vector<std::pair<long, double>> angles;
    angles.reserve(angleBins_.size() + o.angleBins_.size());
    std::merge(angleBins_.begin(), angleBins_.end(), o.angleBins_.begin(), o.angleBins_.end(), std::back_inserter(angles),
               [](const auto& a, const auto& b) { return a.first < b.first; });
    angleBins_.clear();
    for (const auto& a : angles) {
        if (!angleBins_.empty() && angleBins_.back().first == a.first) angleBins_.back().second += a.second;
        else angleBins_.push_back(a);
    }
    if (angleWeights_.empty()) angleWeights_.assign(o.angleWeights_.size(), 0.0);
    for (std::size_t k = 0; k < o.angleWeights_.size(); ++k) angleWeights_[k] += o.angleWeights_[k];
    area3D_ += o.area3D_;
    area2D_ += o.area2D_;
    stretch_ += o.stretch_;
    angle_ += o.angle_;
    bigMax_ = std::max(bigMax_, o.bigMax_);
    angleMax_ = std::max(angleMax_, o.angleMax_);
    sigmaMin_ = std::min(sigmaMin_, o.sigmaMin_);
    sigmaMax_ = std::max(sigmaMax_, o.sigmaMax_);
    samples_ += o.samples_;
    foldovers_ += o.foldovers_;
    degenerate_ += o.degenerate_;
    infinite_ = infinite_ || o.infinite_;
}

DistortionMetrics DistortionSummary::finish() const {
    DistortionMetrics m;
    m.samples = samples_;
    m.foldovers = foldovers_;
    m.degenerate = degenerate_;
    m.areaHistogram = makeHistogram();
    m.angleHistogram = makeHistogram();
    m.area3D = area3D_;
    m.area2D = area2D_;
    if (samples_ == 0) return m;
    if (!(area2D_ > 0.0) || infinite_) {
        m.l2Stretch = m.lInfStretch = m.areaMax = m.angleMax = m.areaMean = m.angleMean = INFINITY;
        return m;
    }
    const double k2 = area2D_ / area3D_;  // σ_normalised = σ · k², Γ_normalised = Γ · k
    m.l2Stretch = std::sqrt(stretch_ * k2 / area3D_);
    m.lInfStretch = bigMax_ * std::sqrt(k2);
    m.angleMean = angle_ / area3D_;
    m.angleMax = angleMax_;
    for (std::size_t b = 0; b < angleWeights_.size(); ++b) m.angleHistogram.fraction[b] = angleWeights_[b] / area3D_;
    m.areaMax = std::max(sigmaMax_ * k2, 1.0 / (sigmaMin_ * k2));
    double sumArea = 0.0;
    for (const Bin& b : bins_) {
        const double above = b.sigmaArea * k2, below = b.areaOverSigma / k2;  // Σ σ' dA, Σ dA / σ'
        const double lo = std::exp2(b.key / 256.0) * k2, hi = std::exp2((b.key + 1) / 256.0) * k2;
        const double value = lo >= 1.0 ? above : hi <= 1.0 ? below : std::max(above, below);
        sumArea += value;
        addTo(m.areaHistogram, value / b.area3D, b.area3D / area3D_);
    }
    m.areaMean = sumArea / area3D_;
    return m;
}

std::array<double, 2> DistortionSummary::within(double limit) const {
    if (!(area3D_ > 0.0) || !(area2D_ > 0.0) || !(limit >= 1.0)) return {0.0, 0.0};
    // The share of a bin [lo, hi) (in log2 units) inside [a, b], by its log length.
    auto part = [](double lo, double hi, double a, double b) {
        return std::clamp((std::min(hi, b) - std::max(lo, a)) / (hi - lo), 0.0, 1.0);
    };
    const double l = std::log2(limit), k2 = std::log2(area2D_ / area3D_);  // log2 σ' = log2 σ + k2
    double area = 0.0, angle = 0.0;
    for (const Bin& b : bins_) area += b.area3D * part(b.key / 256.0 + k2, (b.key + 1) / 256.0 + k2, -l, l);
    for (const auto& [key, dA] : angleBins_) angle += dA * part(key / 256.0, (key + 1) / 256.0, -1.0, l);
    return {std::min(area / area3D_, 1.0), std::min(angle / area3D_, 1.0)};
}

void accumulateContinuous(const Patch& patch, const NurbsSurfaceT<2>& texture, DistortionAccumulator& acc,
                          int cellsPerSpan, double orientation) {
    const NurbsSurface& s = patch.surface;
    std::vector<double> gx, gw;
    detail::gaussLegendre(3, gx, gw);
    const auto polys = trimPolygons(patch);
    const auto eu = detail::cellEdges(s.knotsU, s.orderU, s.countU, cellsPerSpan);
    const auto ev = detail::cellEdges(s.knotsV, s.orderV, s.countV, cellsPerSpan);
    // The nodes (3 Gauss–Legendre points per cell) as a grid, inside the trim (insideTrimGrid);
    // the surface's and the texture's derivatives there on the grid (grid_eval.h); the
    // samples added in the order of the cells.
    const std::vector<double> un = detail::cellNodes(eu, gx), vn = detail::cellNodes(ev, gx);
    const std::size_t nu = un.size();
    const std::vector<char> inside = insideTrimGrid(polys, un, vn);
    acc.reserve(static_cast<std::size_t>(std::count(inside.begin(), inside.end(), 1)));
    // The Jacobians' entries by node, one array each, and their terms in one loop over the grid
    // that the compiler vectorises; the samples then added in the order of the cells.
    const std::size_t n = inside.size();
    std::vector<double> J(10 * n);
    double* const S = J.data();
    double* const T = S + 6 * n;
    detail::forEachJacobian(s, detail::gridBasis(s.knotsU, s.orderU, s.countU, un),
                            detail::gridBasis(s.knotsV, s.orderV, s.countV, vn), inside,
                            [&](std::size_t k, const Eigen::Vector3d& du, const Eigen::Vector3d& dv) {
                                for (int c = 0; c < 3; ++c) {
                                    S[c * n + k] = du[c];
                                    S[(3 + c) * n + k] = dv[c];
                                }
                            });
    detail::forEachJacobian(texture, detail::gridBasis(texture.knotsU, texture.orderU, texture.countU, un),
                            detail::gridBasis(texture.knotsV, texture.orderV, texture.countV, vn), inside,
                            [&](std::size_t k, const Eigen::Vector2d& du, const Eigen::Vector2d& dv) {
                                T[k] = du[0];       // t00
                                T[n + k] = dv[0];   // t01
                                T[2 * n + k] = du[1];  // t10
                                T[3 * n + k] = dv[1];  // t11
                            });
    std::vector<double> terms(4 * n);
    stretchTermsGrid(n, S, T, terms.data());
    const double *const cross = terms.data(), *const det = cross + n, *const big = det + n, *const small = big + n;
    for (std::size_t b = 0; b + 1 < ev.size(); ++b)
        for (std::size_t a = 0; a + 1 < eu.size(); ++a) {
            const double hu = eu[a + 1] - eu[a], hv = ev[b + 1] - ev[b];
            for (int j = 0; j < 3; ++j)
                for (int i = 0; i < 3; ++i) {
                    const std::size_t k = (b * 3 + j) * nu + a * 3 + i;
                    if (!inside[k]) continue;
                    acc.addTerms(cross[k], det[k], big[k], small[k], gw[i] * gw[j] * hu * hv, orientation);
                }
        }
}

void accumulateMesh(const std::vector<Eigen::Vector3d>& positions, const std::vector<Eigen::Vector2d>& uvs,
                    const std::vector<std::array<int, 3>>& triangles, DistortionAccumulator& acc, double orientation) {
    for (const auto& t : triangles) {
        Eigen::Matrix<double, 3, 2> JS;
        JS << positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]];
        Eigen::Matrix2d JT;
        JT << uvs[t[1]] - uvs[t[0]], uvs[t[2]] - uvs[t[0]];
        acc.add(JS, JT, 0.5, orientation);
    }
}

DistortionMetrics continuousDistortion(const Patch& patch, const NurbsSurfaceT<2>& texture, int cellsPerSpan,
                                       double orientation) {
    DistortionAccumulator acc;
    accumulateContinuous(patch, texture, acc, cellsPerSpan, orientation);
    return acc.finish();
}

void writeJson(JsonWriter& w, const DistortionMetrics& m) {
    w.beginObject()
        .field("l2_stretch", m.l2Stretch)
        .field("linf_stretch", m.lInfStretch)
        .field("area_mean", m.areaMean)
        .field("area_max", m.areaMax)
        .field("angle_mean", m.angleMean)
        .field("angle_max", m.angleMax)
        .field("area_3d", m.area3D)
        .field("area_2d", m.area2D)
        .field("foldovers", m.foldovers)
        .field("degenerate", m.degenerate);
    w.key("area_histogram").array(m.areaHistogram.fraction);
    w.key("angle_histogram").array(m.angleHistogram.fraction);
    w.key("histogram_edges").array(std::vector<double>(m.areaHistogram.edges.begin(), m.areaHistogram.edges.end() - 1));
    w.endObject();
}

}  // namespace nurbs_atlas
