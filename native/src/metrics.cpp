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

void addTo(Histogram& h, double value, double weight) {
    const auto it = std::upper_bound(h.edges.begin(), h.edges.end(), value);
    const long k = std::clamp<long>(static_cast<long>(it - h.edges.begin()) - 1, 0, static_cast<long>(h.fraction.size()) - 1);
    h.fraction[k] += weight;
}

}  // namespace

void DistortionAccumulator::add(const Eigen::Matrix<double, 3, 2>& JS, const Eigen::Matrix2d& JT, double measure,
                                double orientation) {
    const double area3D = JS.col(0).cross(JS.col(1)).norm() * measure;
    if (!(area3D > 0.0) || !std::isfinite(area3D)) return;  // a pole or a zero-area triangle: no surface to map
    const double det = JT.determinant();
    if (orientation * det < 0.0) ++foldovers_;
    if (!(std::abs(det) > 0.0) || !std::isfinite(det)) {
        ++degenerate_;
        samples_.push_back({INFINITY, 0.0, area3D, 0.0});
        return;
    }
    const Eigen::Matrix<double, 3, 2> J = JS * JT.inverse();
    const Eigen::Matrix2d G = J.transpose() * J;  // eigenvalues Γ², γ²
    const double tr = G.trace(), dt = std::max(G.determinant(), 0.0);
    const double disc = std::sqrt(std::max(tr * tr / 4.0 - dt, 0.0));
    const double big = std::sqrt(tr / 2.0 + disc);
    const double small = std::sqrt(std::max(tr / 2.0 - disc, 0.0));
    samples_.push_back({big, small, area3D, std::abs(det) * measure});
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
    for (const Sample& s : samples_) {
        m.area3D += s.area3D;
        m.area2D += s.area2D;
    }
    if (samples_.empty() || !(m.area2D > 0.0)) {
        if (!samples_.empty()) m.l2Stretch = m.lInfStretch = m.areaMax = m.angleMax = m.areaMean = m.angleMean = INFINITY;
        return m;
    }
    const double k = std::sqrt(m.area2D / m.area3D);  // Γ_normalised = Γ · k
    double sumStretch = 0.0, sumArea = 0.0, sumAngle = 0.0, weight = 0.0;
    m.lInfStretch = m.areaMax = m.angleMax = 0.0;
    for (const Sample& s : samples_) {
        const double big = s.big * k, small = s.small * k;
        const double sigma = big * small;
        const double area = std::isfinite(sigma) && sigma > 0.0 ? std::max(sigma, 1.0 / sigma) : INFINITY;
        const double angle = small > 0.0 ? big / small : INFINITY;
        sumStretch += 0.5 * (big * big + small * small) * s.area3D;
        sumArea += area * s.area3D;
        sumAngle += angle * s.area3D;
        weight += s.area3D;
        m.lInfStretch = std::max(m.lInfStretch, big);
        m.areaMax = std::max(m.areaMax, area);
        m.angleMax = std::max(m.angleMax, angle);
        addTo(m.areaHistogram, area, s.area3D / m.area3D);
        addTo(m.angleHistogram, angle, s.area3D / m.area3D);
    }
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

DistortionSummary::DistortionSummary(const DistortionAccumulator& acc) {
    samples_ = static_cast<long>(acc.samples_.size());
    foldovers_ = acc.foldovers_;
    degenerate_ = acc.degenerate_;
    Histogram angles = makeHistogram();
    std::vector<Bin> raw;
    raw.reserve(acc.samples_.size());
    std::vector<std::pair<long, double>> rawAngles;
    rawAngles.reserve(acc.samples_.size());
    for (const auto& s : acc.samples_) {
        area3D_ += s.area3D;
        area2D_ += s.area2D;
        const double sigma = s.big * s.small;
        if (!(std::isfinite(sigma) && sigma > 0.0)) {
            infinite_ = true;
            continue;
        }
        const double angle = s.big / s.small;
        stretch_ += 0.5 * (s.big * s.big + s.small * s.small) * s.area3D;
        angle_ += angle * s.area3D;
        bigMax_ = std::max(bigMax_, s.big);
        angleMax_ = std::max(angleMax_, angle);
        addTo(angles, angle, s.area3D);
        sigmaMin_ = std::min(sigmaMin_, sigma);
        sigmaMax_ = std::max(sigmaMax_, sigma);
        raw.push_back({static_cast<long>(std::floor(256.0 * std::log2(sigma))), s.area3D, sigma * s.area3D,
                       s.area3D / sigma});
        rawAngles.emplace_back(static_cast<long>(std::floor(256.0 * std::log2(angle))), s.area3D);
    }
    angleWeights_ = angles.fraction;
    angleBins_ = grouped(
        std::move(rawAngles), [](const std::pair<long, double>& a) { return a.first; },
        [](std::pair<long, double>& into, const std::pair<long, double>& a) { into.second += a.second; });
    bins_ = grouped(
        std::move(raw), [](const Bin& b) { return b.key; },
        [](Bin& into, const Bin& b) {
            into.area3D += b.area3D;
            into.sigmaArea += b.sigmaArea;
            into.areaOverSigma += b.areaOverSigma;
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
    std::vector<Eigen::Matrix<double, 3, 2>> JS(inside.size());
    std::vector<Eigen::Matrix2d> JT(inside.size());
    detail::forEachJacobian(s, detail::gridBasis(s.knotsU, s.orderU, s.countU, un),
                            detail::gridBasis(s.knotsV, s.orderV, s.countV, vn), inside,
                            [&](std::size_t k, const Eigen::Vector3d& du, const Eigen::Vector3d& dv) { JS[k] << du, dv; });
    detail::forEachJacobian(texture, detail::gridBasis(texture.knotsU, texture.orderU, texture.countU, un),
                            detail::gridBasis(texture.knotsV, texture.orderV, texture.countV, vn), inside,
                            [&](std::size_t k, const Eigen::Vector2d& du, const Eigen::Vector2d& dv) { JT[k] << du, dv; });
    for (std::size_t b = 0; b + 1 < ev.size(); ++b)
        for (std::size_t a = 0; a + 1 < eu.size(); ++a) {
            const double hu = eu[a + 1] - eu[a], hv = ev[b + 1] - ev[b];
            for (int j = 0; j < 3; ++j)
                for (int i = 0; i < 3; ++i) {
                    const std::size_t k = (b * 3 + j) * nu + a * 3 + i;
                    if (!inside[k]) continue;
                    acc.add(JS[k], JT[k], gw[i] * gw[j] * hu * hv, orientation);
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
