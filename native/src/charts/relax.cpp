#include "charts/relax.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>

#include "../basis_row.h"

namespace nurbs_atlas::detail {

namespace {

constexpr double kPi = 3.14159265358979323846;
/// Weights of a relaxation's regular terms, in units of the energy's mean diagonal: the ties
/// that keep a pole one point, the smoothness rows and the diagonal that hold what the
/// samples do not reach (a trimmed-away part of the domain).
constexpr double kTie = 1e4, kSmooth = 1e-4, kDiagonal = 1e-8;

/// Control points of a relaxation, one row each: the local step reads and writes them by row.
using Points = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

/// Values and first derivatives of the rational basis at (u,v): control point indices with
/// R, ∂R/∂u and ∂R/∂v.
void rationalBasisDerivatives(const NurbsSurfaceT<2>& s, double u, double v, std::vector<int>& index,
                              std::vector<double>& ru, std::vector<double>& rv) {
    BasisValues bu, bv;
    evaluateBasis(s.knotsU, s.orderU, s.countU, u, 1, bu);
    evaluateBasis(s.knotsV, s.orderV, s.countV, v, 1, bv);
    const int i0 = bu.span - s.orderU + 1, j0 = bv.span - s.orderV + 1;
    double W = 0.0, Wu = 0.0, Wv = 0.0;
    for (int b = 0; b < s.orderV; ++b)
        for (int a = 0; a < s.orderU; ++a) {
            const double w = s.weight(i0 + a, j0 + b);
            W += bu.values[0][a] * bv.values[0][b] * w;
            Wu += bu.values[1][a] * bv.values[0][b] * w;
            Wv += bu.values[0][a] * bv.values[1][b] * w;
        }
    index.clear();
    ru.clear();
    rv.clear();
    for (int b = 0; b < s.orderV; ++b)
        for (int a = 0; a < s.orderU; ++a) {
            const double w = s.weight(i0 + a, j0 + b);
            const double R = bu.values[0][a] * bv.values[0][b] * w / W;
            index.push_back((j0 + b) * s.countU + (i0 + a));
            ru.push_back((bu.values[1][a] * bv.values[0][b] * w - R * Wu) / W);
            rv.push_back((bu.values[0][a] * bv.values[1][b] * w - R * Wv) / W);
        }
}

/// The angle ψ of the rotation (det +1) or reflection (det −1, `sign` < 0) nearest to M:
/// rot(ψ), or rot(ψ) diag(1, −1).
double nearestRotation(const Eigen::Matrix2d& M, int sign) {
    // The rotation nearest to M (or to M diag(1, −1)) has the angle of its conformal part.
    const Eigen::Matrix2d N = sign < 0 ? Eigen::Matrix2d(M * Eigen::Vector2d(1.0, -1.0).asDiagonal()) : M;
    return std::atan2(N(1, 0) - N(0, 1), N(0, 0) + N(1, 1));
}

/// rotation(nearestRotation(M, sign), sign) without the angle: the conformal part of M
/// (or of M diag(1, −1)) normalised.
Eigen::Matrix2d nearestRotationMatrix(const Eigen::Matrix2d& M, int sign) {
    const Eigen::Matrix2d N = sign < 0 ? Eigen::Matrix2d(M * Eigen::Vector2d(1.0, -1.0).asDiagonal()) : M;
    const double a = N(0, 0) + N(1, 1), b = N(1, 0) - N(0, 1), r = std::sqrt(a * a + b * b);
    const double c = r > 0.0 ? a / r : 1.0, s = r > 0.0 ? b / r : 0.0;
    Eigen::Matrix2d R;
    R << c, -s, s, c;
    if (sign < 0) R.col(1) = -R.col(1);
    return R;
}

Eigen::Matrix2d rotation(double psi, int sign) {
    const double c = std::cos(psi), s = std::sin(psi);
    Eigen::Matrix2d R;
    R << c, -s, s, c;
    if (sign < 0) R.col(1) = -R.col(1);
    return R;
}

double wrap(double a) {
    a = std::fmod(a + kPi, 2.0 * kPi);
    if (a < 0) a += 2.0 * kPi;
    return a - kPi;
}

}  // namespace

RigidEnergy rigidEnergy(const Patch& patch, const NurbsSurfaceT<2>& texture, int orientation, int cells) {
    RigidEnergy E;
    E.count = texture.countU * texture.countV;
    const NurbsSurface& s = patch.surface;
    const auto polys = patch.isTrimmed() ? trimPolygons(patch, 8) : std::vector<std::vector<Eigen::Vector2d>>{};
    const auto [du, dv] = keptDomain(patch, polys);
    // Chebyshev nodes: dense along the border and in the corners, where the sewn springs
    // pull and a texture left to extrapolate from interior samples folds first.
    std::vector<double> t(cells), dt(cells);
    for (int k = 0; k < cells; ++k) {
        const double a = kPi * (k + 0.5) / cells;
        t[k] = 0.5 * (1.0 - std::cos(a));
        dt[k] = 0.5 * kPi / cells * std::sin(a);
    }
    std::vector<int> index;
    std::vector<double> ru, rv;
    std::vector<Eigen::Triplet<double>> trip;
    for (int j = 0; j < cells; ++j)
        for (int i = 0; i < cells; ++i) {
            const double u = du[0] + (du[1] - du[0]) * t[i];
            const double v = dv[0] + (dv[1] - dv[0]) * t[j];
            const double cellArea = (du[1] - du[0]) * dt[i] * (dv[1] - dv[0]) * dt[j];
            if (patch.isTrimmed() && !insideTrim(polys, {u, v})) continue;
            const SurfacePoint p = s.evaluate(u, v, 1);
            const Eigen::Vector3d n = p.du.cross(p.dv);
            const double dA = n.norm();
            if (!(dA > 0.0) || !(p.du.norm() > 0.0)) continue;
            const Eigen::Vector3d e1 = p.du.normalized(), e2 = (n / dA).cross(e1);
            Eigen::Matrix2d G;
            G << e1.dot(p.du), e1.dot(p.dv), e2.dot(p.du), e2.dot(p.dv);
            // A cell next to a pole: its metric says little and its inverse a lot.
            const Eigen::JacobiSVD<Eigen::Matrix2d> svd(G);
            if (!(svd.singularValues()(1) > 1e-3 * svd.singularValues()(0))) continue;
            const Eigen::Matrix2d Gi = G.inverse();
            rationalBasisDerivatives(texture, u, v, index, ru, rv);
            RigidSample smp;
            smp.first = static_cast<int>(E.index.size());
            smp.count = static_cast<int>(index.size());
            smp.weight = dA * cellArea;
            Eigen::Matrix2d M = Eigen::Matrix2d::Zero();
            for (std::size_t k = 0; k < index.size(); ++k) {
                const Eigen::Vector2d c(ru[k] * Gi(0, 0) + rv[k] * Gi(1, 0), ru[k] * Gi(0, 1) + rv[k] * Gi(1, 1));
                E.index.push_back(index[k]);
                E.coeff.push_back(c);
                const Eigen::Vector2d x = texture.points[index[k]];
                M.col(0) += c.x() * x;
                M.col(1) += c.y() * x;
            }
            smp.ownAngle = nearestRotation(M, orientation);
            const Eigen::Vector2d* c = E.coeff.data() + smp.first;
            for (std::size_t a = 0; a < index.size(); ++a)
                for (std::size_t b = 0; b < index.size(); ++b)
                    trip.emplace_back(index[a], index[b], smp.weight * c[a].dot(c[b]));
            E.area += smp.weight;
            E.samples.push_back(smp);
        }
    Eigen::SparseMatrix<double> A(E.count, E.count);
    A.setFromTriplets(trip.begin(), trip.end());
    for (int k = 0; k < E.count; ++k) E.trace += A.coeff(k, k);
    E.poles = collapsedEdges(s);
    const Eigen::SparseMatrix<double> T = tieMatrix(texture.countU, texture.countV, E.poles);
    const Eigen::SparseMatrix<double> tie = (T.transpose() * T).pruned();
    const Eigen::SparseMatrix<double> D = differenceMatrix(texture);
    const Eigen::SparseMatrix<double> smooth = (D.transpose() * D).pruned();
    // The three columns and the diagonal merged by row.
    using It = Eigen::SparseMatrix<double>::InnerIterator;
    const bool ties = tie.nonZeros() > 0;
    E.blockStart.assign(E.count + 1, 0);
    for (int j = 0; j < E.count; ++j) {
        It a(A, j), t(tie, j), m(smooth, j);
        bool diagonal = true;  // still to come
        for (;;) {
            int row = diagonal ? j : E.count;
            if (a) row = std::min<int>(row, a.row());
            if (t) row = std::min<int>(row, t.row());
            if (m) row = std::min<int>(row, m.row());
            if (row == E.count) break;
            E.blockRow.push_back(row);
            E.blockA.push_back(a && a.row() == row ? a.value() : 0.0);
            E.blockSmooth.push_back(m && m.row() == row ? m.value() : 0.0);
            if (ties) E.blockTie.push_back(t && t.row() == row ? t.value() : 0.0);
            if (a && a.row() == row) ++a;
            if (t && t.row() == row) ++t;
            if (m && m.row() == row) ++m;
            if (row == j) diagonal = false;
        }
        E.blockStart[j + 1] = static_cast<int>(E.blockRow.size());
    }
    return E;
}

SpringRows springRows(const SeamGraph& g, const std::vector<NurbsSurfaceT<2>>& textures) {
    SpringRows out;
    const int ns = static_cast<int>(g.springs.size());
    out.start.reserve(2 * ns + 1);
    out.start.push_back(0);
    std::vector<std::pair<int, double>> row;
    for (const Spring& sp : g.springs)
        for (int side = 0; side < 2; ++side) {
            const Eigen::Vector2d uv = side == 0 ? sp.uvA : sp.uvB;
            rationalBasisRow(textures[side == 0 ? sp.a : sp.b], uv.x(), uv.y(), row);
            for (const auto& [i, v] : row) {
                out.index.push_back(i);
                out.value.push_back(v);
            }
            out.start.push_back(static_cast<int>(out.index.size()));
        }
    return out;
}

namespace {

/// A relaxation's matrix, both triangles, compressed by columns with sorted rows: each patch's
/// merged block (RigidEnergy::blockStart, its regular terms times `meanDiag`) plus w times the
/// seams' entries `trip` (duplicates summed in their order). Built in one pass over the columns,
/// the seams' entries bucketed by column first: no triplet sort, sum or copy of a matrix.
Eigen::SparseMatrix<double> windowMatrix(const std::vector<int>& group, const std::vector<int>& offset, int N,
                                         const std::vector<RigidEnergy>& energy, double meanDiag,
                                         const std::vector<Eigen::Triplet<double>>& trip, double w) {
    // The seams' entries by column, in their order, then by row within a column (stable).
    std::vector<int> start(N + 1, 0);
    for (const auto& e : trip) ++start[e.col() + 1];
    for (int c = 0; c < N; ++c) start[c + 1] += start[c];
    std::vector<std::pair<int, double>> seam(trip.size());
    {
        std::vector<int> at(start.begin(), start.end() - 1);
        for (const auto& e : trip) seam[at[e.col()]++] = {e.row(), e.value()};
    }
    std::size_t cap = trip.size();
    for (int p : group) cap += energy[p].blockRow.size();
    Eigen::SparseMatrix<double> A(N, N);
    A.resizeNonZeros(static_cast<Eigen::Index>(cap));
    int* outer = A.outerIndexPtr();
    int* inner = A.innerIndexPtr();
    double* value = A.valuePtr();
    const double tie = kTie * meanDiag, smooth = kSmooth * meanDiag, diagonal = kDiagonal * meanDiag;
    int nnz = 0;
    outer[0] = 0;
    for (int p : group) {
        const RigidEnergy& E = energy[p];
        const int o = offset[p];
        const bool ties = !E.blockTie.empty();
        for (int j = 0; j < E.count; ++j) {
            const int c = o + j;
            // This column's seam entries: sorted by row, duplicates summed in place.
            auto* s0 = seam.data() + start[c];
            auto* s1 = seam.data() + start[c + 1];
            // Stable insertion sort: a column holds a few runs, each sorted already (SeamTerms).
            for (auto* x = s0 + 1; x < s1; ++x)
                for (auto* y = x; y != s0 && (y - 1)->first > y->first; --y) std::swap(*(y - 1), *y);
            auto* end = s0;
            for (auto* x = s0; x != s1; ++x) {
                if (end != s0 && (end - 1)->first == x->first)
                    (end - 1)->second += x->second;
                else
                    *end++ = *x;
            }
            int b = E.blockStart[j];
            const int b1 = E.blockStart[j + 1];
            for (auto* x = s0; b != b1 || x != end;) {
                const int rb = b != b1 ? o + E.blockRow[b] : N, rs = x != end ? x->first : N;
                const int row = std::min(rb, rs);
                double v = 0.0;
                if (rb == row) {
                    v = E.blockA[b];
                    if (ties) v += tie * E.blockTie[b];
                    v += smooth * E.blockSmooth[b];
                    if (E.blockRow[b] == j) v += diagonal;
                    ++b;
                }
                if (rs == row) v += w * x->second, ++x;
                inner[nnz] = row;
                value[nnz] = v;
                ++nnz;
            }
            outer[c + 1] = nnz;
        }
    }
    A.resizeNonZeros(nnz);
    return A;
}

using Permutation = Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>;

/// Eigen's LDLᵀ of a matrix already in its elimination order (its upper triangle), solving in the
/// original order. SimplicialLDLT's compute would order it again, or with NaturalOrdering<int>
/// copy it twice: it recognises "no ordering" only as NaturalOrdering<Eigen::Index>, which does
/// not compile with its int permutations.
class OrderedLdlt : public Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper, Eigen::NaturalOrdering<int>> {
public:
    /// `upper` = P A Pᵀ for A's permutation P = `toOrder` (its inverse `fromOrder`).
    OrderedLdlt(const Eigen::SparseMatrix<double>& upper, const Permutation& toOrder, const Permutation& fromOrder) {
        analyzePattern_preordered(upper, true);
        factorize_preordered<true>(upper);
        m_P = toOrder;
        m_Pinv = fromOrder;
    }

    /// solve(b) for both columns of `b` in one pass over L (Eigen's solve walks L once per
    /// column); the same operations in the same order, so the same result.
    Points solve2(const Points& b) const {
        const Eigen::Index n = b.rows();
        Points x(n, 2);
        for (Eigen::Index i = 0; i < n; ++i) x.row(m_P.indices()[i]) = b.row(i);
        using It = Eigen::SparseMatrix<double>::InnerIterator;
        const Eigen::SparseMatrix<double>& L = m_matrix;
        for (Eigen::Index i = 0; i < n; ++i) {
            const double x0 = x(i, 0), x1 = x(i, 1);
            for (It it(L, i); it; ++it) {
                if (it.index() <= i) continue;
                if (x0 != 0.0) x(it.index(), 0) -= x0 * it.value();
                if (x1 != 0.0) x(it.index(), 1) -= x1 * it.value();
            }
        }
        for (Eigen::Index i = 0; i < n; ++i) {
            const double inv = 1.0 / m_diag[i];
            x(i, 0) = inv * x(i, 0);
            x(i, 1) = inv * x(i, 1);
        }
        for (Eigen::Index i = n - 1; i >= 0; --i) {
            double t0 = x(i, 0), t1 = x(i, 1);
            for (It it(L, i); it; ++it) {
                if (it.index() <= i) continue;
                t0 -= it.value() * x(it.index(), 0);
                t1 -= it.value() * x(it.index(), 1);
            }
            x(i, 0) = t0;
            x(i, 1) = t1;
        }
        Points out(n, 2);
        for (Eigen::Index i = 0; i < n; ++i) out.row(m_Pinv.indices()[i]) = x.row(i);
        return out;
    }
};

}  // namespace

SeamTerms::SeamTerms(const SeamGraph& g, const SpringRows& rows)
    : g_(g), rows_(rows), blocks_(g.seams.size()), once_(std::make_unique<std::once_flag[]>(g.seams.size())) {}

const SeamTerms::Blocks& SeamTerms::of(int k) const {
    std::call_once(once_[k], [&]() {
        const Seam& sm = g_.seams[k];
        const bool self = sm.a == sm.b;
        // Each spring's rows on its seam's sides a and b (a self seam: one row, rA − rB).
        std::vector<std::vector<std::pair<int, double>>> ra(sm.springs.size()), rb(sm.springs.size());
        for (std::size_t i = 0; i < sm.springs.size(); ++i) {
            const int s = sm.springs[i];
            const bool aFirst = g_.springs[s].a == sm.a;
            rows_.appendRow(s, aFirst, 0, 1.0, ra[i]);
            rows_.appendRow(s, !aFirst, 0, self ? -1.0 : 1.0, self ? ra[i] : rb[i]);
        }
        // The points the rows reach, numbered locally, and the sums dense on them.
        auto reached = [](const std::vector<std::vector<std::pair<int, double>>>& r) {
            std::vector<int> at;
            for (const auto& row : r)
                for (const auto& e : row) at.push_back(e.first);
            std::sort(at.begin(), at.end());
            at.erase(std::unique(at.begin(), at.end()), at.end());
            return at;
        };
        const std::vector<int> atA = reached(ra), atB = reached(rb);
        const std::size_t na = atA.size(), nb = atB.size();
        auto local = [](const std::vector<int>& at, int i) {
            return static_cast<std::size_t>(std::lower_bound(at.begin(), at.end(), i) - at.begin());
        };
        std::vector<double> aa(na * na, 0.0), bb(nb * nb, 0.0), ab(na * nb, 0.0);  // column-major
        std::vector<std::pair<std::size_t, double>> la, lb;
        for (std::size_t i = 0; i < sm.springs.size(); ++i) {
            la.clear();
            lb.clear();
            for (const auto& [j, v] : ra[i]) la.emplace_back(local(atA, j), v);
            for (const auto& [j, v] : rb[i]) lb.emplace_back(local(atB, j), v);
            for (const auto& [c, u] : la)
                for (const auto& [r, v] : la) aa[c * na + r] += u * v;
            for (const auto& [c, u] : lb) {
                for (const auto& [r, v] : lb) bb[c * nb + r] += u * v;
                for (const auto& [r, v] : la) ab[c * na + r] -= v * u;
            }
        }
        auto emit = [](const std::vector<double>& d, const std::vector<int>& rowsAt, const std::vector<int>& colsAt,
                       std::vector<Entry>& to) {
            const std::size_t nr = rowsAt.size();
            for (std::size_t c = 0; c < colsAt.size(); ++c)
                for (std::size_t r = 0; r < nr; ++r)
                    if (d[c * nr + r] != 0.0) to.push_back({rowsAt[r], colsAt[c], d[c * nr + r]});
        };
        Blocks& b = blocks_[k];
        emit(aa, atA, atA, b.aa);
        emit(bb, atB, atB, b.bb);
        emit(ab, atA, atB, b.ab);
    });
    return blocks_[k];
}

bool relaxChart(const SeamGraph& g, const SpringRows& rows, const SeamTerms& terms, const std::vector<int>& group,
                const std::vector<int>& springs, const std::vector<RigidEnergy>& energy,
                const std::vector<int>& orientation, const RotationBound& bound, const RelaxOptions& opt,
                std::vector<NurbsSurfaceT<2>>& textures) {
    std::vector<int> offset(textures.size(), -1);
    int N = 0;
    for (int p : group) {
        offset[p] = N;
        N += energy[p].count;
    }
    if (N == 0) return false;
    double area = 0.0, trace = 0.0;
    for (int p : group) {
        area += energy[p].area;
        trace += energy[p].trace;
    }
    if (!(area > 0.0)) return false;
    const double meanDiag = std::max(trace / N, 1e-300);
    // Springs: κ |T_a(uvA) − T_b(uvB)|², κ per spring in units of the energy's diagonal. An
    // end on a patch outside the group is a fixed point: its seam's block on the moving side
    // enters the matrix, and the fixed end's position the right-hand side.
    const double w = opt.seamStiffness * meanDiag;
    std::vector<std::pair<int, double>> ra;
    std::vector<std::pair<int, Eigen::Vector2d>> springRhs;
    std::vector<int> seams;
    for (int s : springs) {
        const Spring& sp = g.springs[s];
        seams.push_back(sp.seam);
        const bool movesA = offset[sp.a] >= 0, movesB = offset[sp.b] >= 0;
        if (movesA == movesB) continue;
        ra.clear();
        const Eigen::Vector2d fixed = movesA ? Eigen::Vector2d(rows.at(textures[sp.b], s, false))
                                             : Eigen::Vector2d(rows.at(textures[sp.a], s, true));
        rows.appendRow(s, movesA, movesA ? offset[sp.a] : offset[sp.b], 1.0, ra);
        for (const auto& [c, v] : ra) springRhs.emplace_back(c, w * v * fixed);
    }
    std::sort(seams.begin(), seams.end());
    seams.erase(std::unique(seams.begin(), seams.end()), seams.end());
    std::vector<Eigen::Triplet<double>> trip;
    for (int k : seams) {
        const Seam& sm = g.seams[k];
        const SeamTerms::Blocks& blocks = terms.of(k);
        const int oa = offset[sm.a], ob = offset[sm.b];
        if (oa >= 0)
            for (const auto& e : blocks.aa) trip.emplace_back(oa + e.row, oa + e.col, e.value);
        if (sm.a == sm.b) continue;
        if (ob >= 0)
            for (const auto& e : blocks.bb) trip.emplace_back(ob + e.row, ob + e.col, e.value);
        if (oa >= 0 && ob >= 0)
            for (const auto& e : blocks.ab) {
                trip.emplace_back(oa + e.row, ob + e.col, e.value);
                trip.emplace_back(ob + e.col, oa + e.row, e.value);
            }
    }
    const Eigen::SparseMatrix<double> A = windowMatrix(group, offset, N, energy, meanDiag, trip, w);
    // A fill-reducing order (approximate minimum degree) of A's pattern, which is symmetric and
    // complete already: Eigen's AMDOrdering would first build Aᵀ + A from one triangle again.
    Permutation toOrder, fromOrder;
    {
        Eigen::SparseMatrix<double> pattern = A;
        Eigen::internal::minimum_degree_ordering(pattern, fromOrder);
    }
    toOrder = fromOrder.inverse();
    Eigen::SparseMatrix<double> ordered(N, N);
    ordered.selfadjointView<Eigen::Upper>() = A.selfadjointView<Eigen::Lower>().twistedBy(toOrder);
    const OrderedLdlt ldlt(ordered, toOrder, fromOrder);
    if (ldlt.info() != Eigen::Success) return false;

    // The right-hand side's constant part: the smoothness and diagonal terms hold the
    // displacement, so they pull towards where the points are; the fixed spring ends.
    Points P0(N, 2);
    for (int p : group)
        for (int k = 0; k < energy[p].count; ++k) P0.row(offset[p] + k) = textures[p].points[k].transpose();
    Points regRhs(N, 2);
    for (int p : group) {
        const RigidEnergy& E = energy[p];
        const auto block = P0.middleRows(offset[p], E.count);
        // kSmooth DᵀD times the points, from the block's columns (the scale taken onto each
        // entry, as Eigen's product of the matrix takes it: the same right-hand side).
        Points smoothed = Points::Zero(E.count, 2);
        for (int j = 0; j < E.count; ++j)
            for (int b = E.blockStart[j]; b < E.blockStart[j + 1]; ++b)
                if (E.blockSmooth[b] != 0.0) smoothed.row(E.blockRow[b]) += (kSmooth * E.blockSmooth[b]) * block.row(j);
        regRhs.middleRows(offset[p], E.count) = meanDiag * (smoothed + kDiagonal * block);
    }
    for (const auto& [i, x] : springRhs) regRhs.row(i) += x.transpose();
    Points P = P0;
    // The local/global iterations converge linearly, slowly where the window is far from its
    // rest: they stop once no control point moves by more than opt.tolerance of its size.
    const double size = (P0.colwise().maxCoeff() - P0.colwise().minCoeff()).norm();
    for (int it = 0; it < opt.iterations; ++it) {
        Points B = regRhs;
        for (int p : group) {
            const int o = offset[p];
            const RigidEnergy& E = energy[p];
            for (const RigidSample& smp : E.samples) {
                const int* index = E.index.data() + smp.first;
                const Eigen::Vector2d* c = E.coeff.data() + smp.first;
                Eigen::Matrix2d M = Eigen::Matrix2d::Zero();
                for (int k = 0; k < smp.count; ++k) M.noalias() += P.row(o + index[k]).transpose() * c[k].transpose();
                Eigen::Matrix2d Q;
                if (bound.alpha[p] < kPi) {
                    // The patch's turn from its own flattening here, within the alignment's bound.
                    const double turn = wrap(nearestRotation(M, orientation[p]) - smp.ownAngle);
                    Q = rotation(smp.ownAngle + bound.theta0[p] +
                                     std::clamp(wrap(turn - bound.theta0[p]), -bound.alpha[p], bound.alpha[p]),
                                 orientation[p]);
                } else {
                    Q = nearestRotationMatrix(M, orientation[p]);
                }
                const Eigen::Matrix2d WQ = smp.weight * Q;
                for (int k = 0; k < smp.count; ++k) B.row(o + index[k]).noalias() += (WQ * c[k]).transpose();
            }
        }
        const Points next = ldlt.solve2(B);
        if (!next.allFinite()) return false;
        const double moved = (next - P).rowwise().norm().maxCoeff();
        P = next;
        if (moved < opt.tolerance * size) break;
    }
    for (int p : group) {
        NurbsSurfaceT<2>& t = textures[p];
        for (int k = 0; k < energy[p].count; ++k) t.points[k] = P.row(offset[p] + k).transpose();
        // The ties hold a pole together up to their weight; it is one point exactly.
        const auto& e = energy[p].poles;
        auto snap = [&](int i0, int j0, int di, int dj, int m) {
            Eigen::Vector2d mean = Eigen::Vector2d::Zero();
            for (int k = 0; k < m; ++k) mean += t.points[(j0 + k * dj) * t.countU + i0 + k * di];
            for (int k = 0; k < m; ++k) t.points[(j0 + k * dj) * t.countU + i0 + k * di] = mean / m;
        };
        if (e[0]) snap(0, 0, 0, 1, t.countV);
        if (e[1]) snap(t.countU - 1, 0, 0, 1, t.countV);
        if (e[2]) snap(0, 0, 1, 0, t.countU);
        if (e[3]) snap(0, t.countV - 1, 1, 0, t.countU);
    }
    return true;
}

}  // namespace nurbs_atlas::detail
