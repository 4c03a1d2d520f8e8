#include "nurbs_atlas/flatten.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "union_find.h"

namespace nurbs_atlas {

namespace {

struct Spring {
    int a, b;
    double rest;
};

int vid(const FlattenResult& r, int i, int j) { return j * (r.cellsU + 1) + i; }

/// The rest length below which a spring counts as zero (a pole, a collapsed edge):
/// `zeroLength` × the diagonal of the active vertices' box.
double zeroRestLength(const FlattenResult& r, double zeroLength) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    for (std::size_t k = 0; k < r.points.size(); ++k)
        if (r.active[k]) {
            lo = lo.cwiseMin(r.points[k]);
            hi = hi.cwiseMax(r.points[k]);
        }
    return zeroLength * std::max((hi - lo).norm(), 1e-300);
}

/// Springs of the active cells: grid edges (each once) and diagonals. Springs of
/// (near) zero rest length are dropped: they would divide by zero and carry no
/// information about the shape.
std::vector<Spring> buildSprings(const FlattenResult& r, Diagonals diagonals, double zeroLength, int* dropped) {
    const int cu = r.cellsU, cv = r.cellsV;
    auto cellActive = [&](int i, int j) { return i >= 0 && j >= 0 && i < cu && j < cv && r.activeCell[j * cu + i]; };
    const double minRest = zeroRestLength(r, zeroLength);
    std::vector<Spring> springs;
    int drop = 0;
    auto add = [&](int a, int b) {
        a = r.weld[a];
        b = r.weld[b];
        const double L = (r.points[a] - r.points[b]).norm();
        if (!(L > minRest)) {
            ++drop;
            return;
        }
        springs.push_back({a, b, L});
    };
    for (int j = 0; j <= cv; ++j)
        for (int i = 0; i < cu; ++i)
            if (cellActive(i, j) || cellActive(i, j - 1)) add(vid(r, i, j), vid(r, i + 1, j));
    for (int j = 0; j < cv; ++j)
        for (int i = 0; i <= cu; ++i)
            if (cellActive(i, j) || cellActive(i - 1, j)) add(vid(r, i, j), vid(r, i, j + 1));
    for (int j = 0; j < cv; ++j)
        for (int i = 0; i < cu; ++i) {
            if (!cellActive(i, j)) continue;
            if (diagonals != Diagonals::None) add(vid(r, i, j), vid(r, i + 1, j + 1));
            if (diagonals == Diagonals::Two) add(vid(r, i + 1, j), vid(r, i, j + 1));
        }
    if (dropped) *dropped = drop;
    return springs;
}

double energyOf(const std::vector<Spring>& springs, const std::vector<Eigen::Vector2d>& t) {
    double e = 0.0;
    for (const Spring& s : springs) {
        const double r = (t[s.a] - t[s.b]).norm() / s.rest - 1.0;
        e += r * r;
    }
    return e;
}

/// The widest turn around a pole (radians) at which its grid row is welded to one point.
constexpr double kWeldPoleAngle = 2.0 * M_PI / 3.0;

/// Grid over the domain, or over the outer trim loop's bounding box; active cells.
void sampleGrid(const Patch& patch, const FlattenOptions& opt, FlattenResult& r) {
    const NurbsSurface& s = patch.surface;
    r.cellsU = autoGridCells(s, opt.gridCells, true);
    r.cellsV = autoGridCells(s, opt.gridCells, false);
    auto du = s.domainU(), dv = s.domainV();
    const auto polys = trimPolygons(patch);
    if (!polys.empty()) {
        Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = -lo;
        for (std::size_t l = 0; l < polys.size(); ++l) {
            if (!patch.trims[l].outer) continue;
            for (const auto& q : polys[l]) {
                lo = lo.cwiseMin(q);
                hi = hi.cwiseMax(q);
            }
        }
        if (lo.x() < hi.x() && lo.y() < hi.y()) {
            du = {std::max(du[0], lo.x()), std::min(du[1], hi.x())};
            dv = {std::max(dv[0], lo.y()), std::min(dv[1], hi.y())};
        }
    }
    const int nu = r.cellsU + 1, nv = r.cellsV + 1;
    r.params.resize(static_cast<std::size_t>(nu) * nv);
    r.points.resize(r.params.size());
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            // Exact end values, so the grid border lies on the domain border.
            const double u = i == r.cellsU ? du[1] : du[0] + (du[1] - du[0]) * i / r.cellsU;
            const double v = j == r.cellsV ? dv[1] : dv[0] + (dv[1] - dv[0]) * j / r.cellsV;
            r.params[vid(r, i, j)] = {u, v};
            r.points[vid(r, i, j)] = s.evaluatePoint(u, v);
        }
    r.activeCell.assign(static_cast<std::size_t>(r.cellsU) * r.cellsV, polys.empty() ? 1 : 0);
    if (!polys.empty()) {
        for (int j = 0; j < r.cellsV; ++j)
            for (int i = 0; i < r.cellsU; ++i) {
                const Eigen::Vector2d a = r.params[vid(r, i, j)], b = r.params[vid(r, i + 1, j + 1)];
                bool any = insideTrim(polys, 0.5 * (a + b));
                for (int c = 0; c < 4 && !any; ++c)
                    any = insideTrim(polys, r.params[vid(r, i + (c & 1), j + (c >> 1))]);
                r.activeCell[j * r.cellsU + i] = any;
            }
        // Thin kept regions between samples: a cell holding a trim vertex is kept too.
        for (const auto& poly : polys)
            for (const auto& q : poly) {
                const int i = static_cast<int>(std::floor((q.x() - du[0]) / (du[1] - du[0]) * r.cellsU));
                const int j = static_cast<int>(std::floor((q.y() - dv[0]) / (dv[1] - dv[0]) * r.cellsV));
                if (i >= 0 && j >= 0 && i < r.cellsU && j < r.cellsV) r.activeCell[j * r.cellsU + i] = 1;
            }
    }
    r.active.assign(r.params.size(), 0);
    for (int j = 0; j < r.cellsV; ++j)
        for (int i = 0; i < r.cellsU; ++i)
            if (r.activeCell[j * r.cellsU + i])
                for (int c = 0; c < 4; ++c) r.active[vid(r, i + (c & 1), j + (c >> 1))] = 1;
    // A grid border whose active vertices are one 3D point (within the springs' zero
    // length) is welded to one vertex: the pole is one point of the flattening, as of the
    // texture NURBS, whose pole control points the fit ties. Left apart, the teapot's
    // bottom patches stopped fold-free at energy 14.4 (2.9 with two folds at the pole);
    // welded, 3.45 without a fold, for Newton and the paper solver alike.
    const double minRest = zeroRestLength(r, opt.zeroLength);
    detail::UnionFind weld(static_cast<int>(r.params.size()));
    // Only where the patch turns around the pole by at most kWeldPoleAngle (the
    // teapot's bottom: a quarter turn). Around a wider pole (Blender's sphere, a dome of
    // revolution: a full turn; trj3's half-sphere faces) the welded pole is the centre
    // of a wide fan whose rim the patch's own spline space cannot follow, and the fit
    // folds (8 samples on the sphere fixture); left apart, the pole opens into a short
    // edge instead, and the fit ties it back to one point.
    auto turnAround = [&](int i0, int j0, int di, int dj, int count) {
        // Σ of the 3D angles at the pole between consecutive grid neighbours one row in.
        const int oi = di ? 0 : (i0 == 0 ? 1 : -1), oj = dj ? 0 : (j0 == 0 ? 1 : -1);
        const Eigen::Vector3d P = r.points[vid(r, i0, j0)];
        double sum = 0.0;
        for (int k = 0; k + 1 < count; ++k) {
            const int a = vid(r, i0 + k * di + oi, j0 + k * dj + oj), b = vid(r, i0 + (k + 1) * di + oi, j0 + (k + 1) * dj + oj);
            if (!r.active[a] || !r.active[b]) continue;
            const Eigen::Vector3d x = r.points[a] - P, y = r.points[b] - P;
            sum += std::atan2(x.cross(y).norm(), x.dot(y));
        }
        return sum;
    };
    auto border = [&](int i0, int j0, int di, int dj, int count) {
        std::vector<int> ids;
        for (int k = 0; k < count; ++k) {
            const int v = vid(r, i0 + k * di, j0 + k * dj);
            if (r.active[v]) ids.push_back(v);
        }
        if (ids.size() < 2) return;
        for (int v : ids)
            if (!((r.points[v] - r.points[ids[0]]).norm() <= minRest)) return;
        if (turnAround(i0, j0, di, dj, count) > kWeldPoleAngle) return;
        for (int v : ids) weld.unite(ids[0], v);
    };
    border(0, 0, 1, 0, r.cellsU + 1);
    border(0, r.cellsV, 1, 0, r.cellsU + 1);
    border(0, 0, 0, 1, r.cellsV + 1);
    border(r.cellsU, 0, 0, 1, r.cellsV + 1);
    r.weld.resize(r.params.size());
    for (std::size_t v = 0; v < r.weld.size(); ++v) r.weld[v] = weld.find(static_cast<int>(v));
}

/// Paper Fig. 3: from the grid centre, the centre row and column keep their 3D
/// edge lengths along straight lines; every other vertex is placed where its
/// u- and v-edge lengths both match (the circle intersection nearest the
/// parallelogram prediction).
std::vector<Eigen::Vector2d> startParameterisation(const FlattenResult& r) {
    const int cu = r.cellsU, cv = r.cellsV;
    std::vector<Eigen::Vector2d> t(r.points.size(), Eigen::Vector2d::Zero());
    auto L = [&](int a, int b) { return (r.points[a] - r.points[b]).norm(); };
    const int ci = cu / 2, cj = cv / 2;
    for (int i = ci + 1; i <= cu; ++i) t[vid(r, i, cj)] = t[vid(r, i - 1, cj)] + Eigen::Vector2d(L(vid(r, i, cj), vid(r, i - 1, cj)), 0);
    for (int i = ci - 1; i >= 0; --i) t[vid(r, i, cj)] = t[vid(r, i + 1, cj)] - Eigen::Vector2d(L(vid(r, i, cj), vid(r, i + 1, cj)), 0);
    for (int j = cj + 1; j <= cv; ++j) t[vid(r, ci, j)] = t[vid(r, ci, j - 1)] + Eigen::Vector2d(0, L(vid(r, ci, j), vid(r, ci, j - 1)));
    for (int j = cj - 1; j >= 0; --j) t[vid(r, ci, j)] = t[vid(r, ci, j + 1)] - Eigen::Vector2d(0, L(vid(r, ci, j), vid(r, ci, j + 1)));
    auto place = [&](int i, int j, int si, int sj) {
        const int a = vid(r, i - si, j), b = vid(r, i, j - sj), c = vid(r, i - si, j - sj), k = vid(r, i, j);
        const Eigen::Vector2d pred = t[a] + t[b] - t[c];
        const double ra = L(k, a), rb = L(k, b);
        const Eigen::Vector2d A = t[a], B = t[b];
        const double d = (B - A).norm();
        const double scale = ra + rb + d;
        if (ra <= 1e-12 * scale) { t[k] = A; return; }
        if (rb <= 1e-12 * scale) { t[k] = B; return; }
        if (d <= 1e-12 * scale || d > ra + rb || d < std::abs(ra - rb)) { t[k] = pred; return; }
        const double x = (d * d + ra * ra - rb * rb) / (2 * d);
        const double h = std::sqrt(std::max(ra * ra - x * x, 0.0));
        const Eigen::Vector2d e = (B - A) / d, n(-e.y(), e.x());
        const Eigen::Vector2d p1 = A + x * e + h * n, p2 = A + x * e - h * n;
        t[k] = (p1 - pred).squaredNorm() <= (p2 - pred).squaredNorm() ? p1 : p2;
    };
    for (int i = ci + 1; i <= cu; ++i) {
        for (int j = cj + 1; j <= cv; ++j) place(i, j, 1, 1);
        for (int j = cj - 1; j >= 0; --j) place(i, j, 1, -1);
    }
    for (int i = ci - 1; i >= 0; --i) {
        for (int j = cj + 1; j <= cv; ++j) place(i, j, -1, 1);
        for (int j = cj - 1; j >= 0; --j) place(i, j, -1, -1);
    }
    return t;
}

int countFlipped(const FlattenResult& r, const std::vector<Eigen::Vector2d>& t, double orientation);

/// Least-squares conformal map of the grid triangles (Lévy et al. 2002), two
/// far-apart vertices pinned, then scaled to the spring rest lengths: a start
/// without the error build-up of Fig. 3's growth on strongly non-uniform grids.
/// Counter-clockwise in (u,v) order, like the surface seen along S_u × S_v.
std::vector<Eigen::Vector2d> conformalStart(const FlattenResult& r, const std::vector<Spring>& springs,
                                            const std::vector<Eigen::Vector2d>& fallback) {
    std::vector<int> index(r.points.size(), -1);
    std::vector<int> verts;
    for (const Spring& s : springs)
        for (int v : {s.a, s.b})
            if (index[v] < 0) {
                index[v] = static_cast<int>(verts.size());
                verts.push_back(v);
            }
    const int n = static_cast<int>(verts.size());
    if (n < 3) return fallback;
    // Pins: the two active vertices farthest apart among the corners of the active set.
    int a = verts.front(), b = verts.back();
    {
        double best = -1.0;
        const int cand[4] = {verts.front(), verts.back(), verts[n / 4], verts[3 * n / 4]};
        for (int x : cand)
            for (int y : cand) {
                const double d = (r.points[x] - r.points[y]).squaredNorm();
                if (d > best) {
                    best = d;
                    a = x;
                    b = y;
                }
            }
    }
    const double pinDist = (r.points[a] - r.points[b]).norm();
    if (!(pinDist > 0.0)) return fallback;
    std::vector<Eigen::Triplet<double>> rows;
    int row = 0;
    Eigen::VectorXd pinned = Eigen::VectorXd::Zero(2 * n);
    // Edges shorter than the springs' zero length are collapsed (a pole), whatever
    // rounding left of them: a pole row evaluated at a large coordinate offset is
    // 1e-15 long, not 0, and must not enter the system with weight 1/sqrt(area).
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const auto& p : r.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const double minEdge = 1e-9 * (hi - lo).norm();
    auto triangle = [&](int v0, int v1, int v2) {
        const Eigen::Vector3d e1 = r.points[v1] - r.points[v0], e2 = r.points[v2] - r.points[v0];
        if (e1.norm() <= minEdge || e2.norm() <= minEdge || (e2 - e1).norm() <= minEdge) return;  // a pole
        const Eigen::Vector3d nrm = e1.cross(e2);
        const double area2 = nrm.norm();
        if (!(area2 > 1e-14 * (e1.squaredNorm() + e2.squaredNorm()))) return;  // degenerate
        const double l1 = e1.norm();
        const Eigen::Vector2d q[3] = {{0.0, 0.0}, {l1, 0.0}, {e2.dot(e1) / l1, area2 / l1}};
        const int id[3] = {v0, v1, v2};
        const double scale = 1.0 / std::sqrt(area2);
        for (int j = 0; j < 3; ++j) {
            const Eigen::Vector2d w = q[(j + 2) % 3] - q[(j + 1) % 3];  // W_j = (x_{j+2}-x_{j+1}) + i (y_{j+2}-y_{j+1})
            const int c = index[id[j]];
            // Re: a u - b v ; Im: b u + a v
            rows.emplace_back(row, 2 * c, scale * w.x());
            rows.emplace_back(row, 2 * c + 1, -scale * w.y());
            rows.emplace_back(row + 1, 2 * c, scale * w.y());
            rows.emplace_back(row + 1, 2 * c + 1, scale * w.x());
        }
        row += 2;
    };
    for (int j = 0; j < r.cellsV; ++j)
        for (int i = 0; i < r.cellsU; ++i) {
            if (!r.activeCell[j * r.cellsU + i]) continue;
            const int v00 = r.weld[vid(r, i, j)], v10 = r.weld[vid(r, i + 1, j)];
            const int v11 = r.weld[vid(r, i + 1, j + 1)], v01 = r.weld[vid(r, i, j + 1)];
            if (index[v00] < 0 || index[v10] < 0 || index[v11] < 0 || index[v01] < 0) continue;
            triangle(v00, v10, v11);
            triangle(v00, v11, v01);
        }
    if (row == 0) return fallback;
    Eigen::SparseMatrix<double> M(row, 2 * n);
    M.setFromTriplets(rows.begin(), rows.end());
    // Pins as heavy soft constraints keep the system one sparse Cholesky solve.
    Eigen::SparseMatrix<double> A = M.transpose() * M;
    double meanDiag = 0.0;
    for (int k = 0; k < 2 * n; ++k) meanDiag += A.coeff(k, k);
    const double big = 1e8 * meanDiag / (2 * n);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * n);
    // Vertices only in degenerate triangles (the far end of a pole row) have no row:
    // a faint pull towards the fallback start keeps the system definite.
    const double faint = 1e-9 * meanDiag / (2 * n);
    for (int k = 0; k < n; ++k)
        for (int c = 0; c < 2; ++c) {
            A.coeffRef(2 * k + c, 2 * k + c) += faint;
            rhs(2 * k + c) = faint * fallback[verts[k]][c];
        }
    for (int k : {2 * index[a], 2 * index[a] + 1, 2 * index[b], 2 * index[b] + 1}) A.coeffRef(k, k) += big;
    rhs(2 * index[a]) += big * fallback[a].x();
    rhs(2 * index[a] + 1) += big * fallback[a].y();
    const Eigen::Vector2d toB = fallback[b] - fallback[a];
    const Eigen::Vector2d pinB = fallback[a] + (toB.norm() > 0.0 ? Eigen::Vector2d(toB / toB.norm() * pinDist)
                                                                 : Eigen::Vector2d(pinDist, 0.0));
    rhs(2 * index[b]) += big * pinB.x();
    rhs(2 * index[b] + 1) += big * pinB.y();
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
    if (ldlt.info() != Eigen::Success) return fallback;
    const Eigen::VectorXd x = ldlt.solve(rhs);
    std::vector<Eigen::Vector2d> t = fallback;
    for (int k = 0; k < n; ++k) t[verts[k]] = Eigen::Vector2d(x(2 * k), x(2 * k + 1));
    // The scale that minimises Σ (s·l/L − 1)².
    double num = 0.0, den = 0.0;
    for (const Spring& s : springs) {
        const double q = (t[s.a] - t[s.b]).norm() / s.rest;
        num += q;
        den += q * q;
    }
    if (!(den > 0.0) || !std::isfinite(num / den)) return fallback;
    for (int k : verts) t[k] *= num / den;
    for (const auto& q : t)
        if (!std::isfinite(q.x()) || !std::isfinite(q.y())) return fallback;
    return t;
}

/// Projected Newton: per spring the Hessian of r² with its negative-curvature
/// part (compressed springs) dropped, so the system is positive semi-definite;
/// a tiny Levenberg term fixes the rigid-motion gauge.
void solveNewton(const std::vector<Spring>& springs, std::vector<Eigen::Vector2d>& t, const FlattenOptions& opt,
                 FlattenResult& r, double orientation) {
    std::vector<int> index(t.size(), -1);
    int n = 0;
    for (const Spring& s : springs)
        for (int v : {s.a, s.b})
            if (index[v] < 0) index[v] = n++;
    if (n == 0) {
        r.converged = true;
        return;
    }
    const int maxIt = opt.maxIterations > 0 ? opt.maxIterations : 100;
    // The Hessian's pattern is the springs' and never changes: its lower triangle is laid
    // out once, each spring's entries get fixed slots in it, and every iteration only
    // overwrites the values (no triplets, sorting or allocation per iteration; the
    // symbolic factorisation is done once).
    Eigen::SparseMatrix<double> H(2 * n, 2 * n);
    {
        std::vector<Eigen::Triplet<double>> pattern;
        pattern.reserve(springs.size() * 10 + 2 * n);
        auto lower = [&](int r0, int c0) {  // a 2×2 block at (r0, c0), lower part only
            for (int x = 0; x < 2; ++x)
                for (int y = 0; y < 2; ++y)
                    if (r0 + x >= c0 + y) pattern.emplace_back(r0 + x, c0 + y, 0.0);
        };
        for (const Spring& sp : springs) {
            const int ia = 2 * index[sp.a], ib = 2 * index[sp.b];
            lower(ia, ia);
            lower(ib, ib);
            if (ia > ib) lower(ia, ib);
            else lower(ib, ia);
        }
        for (int k = 0; k < 2 * n; ++k) pattern.emplace_back(k, k, 0.0);
        H.setFromTriplets(pattern.begin(), pattern.end());
        H.makeCompressed();
    }
    auto slot = [&](int row, int col) {  // position of (row, col), row >= col, in H's values
        const int* begin = H.innerIndexPtr() + H.outerIndexPtr()[col];
        const int* end = H.innerIndexPtr() + H.outerIndexPtr()[col + 1];
        return static_cast<int>(std::lower_bound(begin, end, row) - H.innerIndexPtr());
    };
    // Per spring: slots of its a-a block (00, 10, 11), b-b block, and the a-b block (4, as
    // stored: row block first), with whether that block is stored transposed.
    struct Slots {
        int aa[3], bb[3], ab[4];
        bool transposed;
    };
    std::vector<Slots> slots(springs.size());
    for (std::size_t k = 0; k < springs.size(); ++k) {
        const int ia = 2 * index[springs[k].a], ib = 2 * index[springs[k].b];
        Slots& q = slots[k];
        q.aa[0] = slot(ia, ia), q.aa[1] = slot(ia + 1, ia), q.aa[2] = slot(ia + 1, ia + 1);
        q.bb[0] = slot(ib, ib), q.bb[1] = slot(ib + 1, ib), q.bb[2] = slot(ib + 1, ib + 1);
        q.transposed = ia < ib;
        const int r0 = q.transposed ? ib : ia, c0 = q.transposed ? ia : ib;
        for (int x = 0; x < 2; ++x)
            for (int y = 0; y < 2; ++y) q.ab[2 * x + y] = slot(r0 + x, c0 + y);
    }
    std::vector<int> diagonal(2 * n);
    for (int k = 0; k < 2 * n; ++k) diagonal[k] = slot(k, k);
    std::vector<double> assembled(H.nonZeros());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
    ldlt.analyzePattern(H);
    Eigen::VectorXd g(2 * n), step(2 * n);
    double E = energyOf(springs, t);
    double lambdaScale = 1e-9;
    const double floorE = 1e-26 * static_cast<double>(springs.size());
    std::vector<Eigen::Vector2d> trial(t.size());
    // Injectivity-preserving line search: a step may not add flipped cells, so a
    // fold-free start stays fold-free (the edge-length energy alone does not see flips).
    int flipped = opt.preventFoldovers ? countFlipped(r, t, orientation) : 0;
    for (int it = 0; it < maxIt; ++it) {
        if (E <= floorE) {
            r.converged = true;
            break;
        }
        std::fill(assembled.begin(), assembled.end(), 0.0);
        g.setZero();
        double diagSum = 0.0;
        for (std::size_t k = 0; k < springs.size(); ++k) {
            const Spring& s = springs[k];
            const Eigen::Vector2d d = t[s.a] - t[s.b];
            const double len = d.norm();
            const double res = len / s.rest - 1.0;
            Eigen::Matrix2d B;
            if (len > 1e-14 * s.rest) {
                const Eigen::Vector2d dh = d / len;
                const Eigen::Vector2d grad = 2.0 * res * dh / s.rest;
                g.segment<2>(2 * index[s.a]) += grad;
                g.segment<2>(2 * index[s.b]) -= grad;
                const Eigen::Matrix2d P = dh * dh.transpose();
                B = 2.0 * (P / (s.rest * s.rest) + std::max(res, 0.0) / (s.rest * len) * (Eigen::Matrix2d::Identity() - P));
            } else {
                B = 2.0 / (s.rest * s.rest) * Eigen::Matrix2d::Identity();
            }
            diagSum += 2.0 * B.trace();
            const Slots& q = slots[k];
            const double lowerB[3] = {B(0, 0), B(1, 0), B(1, 1)};
            for (int e = 0; e < 3; ++e) {
                assembled[q.aa[e]] += lowerB[e];
                assembled[q.bb[e]] += lowerB[e];
            }
            for (int x = 0; x < 2; ++x)
                for (int y = 0; y < 2; ++y) assembled[q.ab[2 * x + y]] -= q.transposed ? B(y, x) : B(x, y);
        }
        bool accepted = false;
        for (int attempt = 0; attempt < 8 && !accepted; ++attempt) {
            const double lambda = lambdaScale * diagSum / (2.0 * n);
            std::copy(assembled.begin(), assembled.end(), H.valuePtr());
            for (int k = 0; k < 2 * n; ++k) H.valuePtr()[diagonal[k]] += lambda;
            ldlt.factorize(H);
            if (ldlt.info() != Eigen::Success) {
                lambdaScale *= 100.0;
                continue;
            }
            step = -ldlt.solve(g);
            const double slope = g.dot(step);
            if (!(slope < 0.0)) {
                lambdaScale *= 100.0;
                continue;
            }
            double alpha = 1.0;
            for (int ls = 0; ls < 30; ++ls) {
                for (std::size_t v = 0; v < t.size(); ++v)
                    trial[v] = index[v] >= 0 ? Eigen::Vector2d(t[v] + alpha * step.segment<2>(2 * index[v])) : t[v];
                const double Et = energyOf(springs, trial);
                if (!(Et <= E + 1e-4 * alpha * slope)) {
                    alpha *= 0.5;
                    continue;
                }
                const int trialFlipped = opt.preventFoldovers ? countFlipped(r, trial, orientation) : 0;
                if (trialFlipped <= flipped) {
                    const double decrease = E - Et;
                    t.swap(trial);
                    flipped = trialFlipped;
                    accepted = true;
                    r.iterations = it + 1;
                    if (decrease <= opt.tolerance * E) r.converged = true;
                    E = Et;
                    break;
                }
                alpha *= 0.5;
            }
            if (!accepted) lambdaScale *= 100.0;
        }
        if (!accepted) {
            r.converged = true;  // no descent direction left: a stationary point to working precision
            break;
        }
        lambdaScale = std::max(lambdaScale * 0.1, 1e-12);
        if (r.converged) break;
    }
    r.energy = E;
}

/// The published solver: Gauss–Seidel over the vertices, each moved to the
/// minimiser of the majorised 1-ring energy Σ_j (‖t_i − t_j‖ − L_j)² / L_j²
/// (monotone, converges to a local minimum, slowly).
void solvePaper(const std::vector<Spring>& springs, std::vector<Eigen::Vector2d>& t, const FlattenOptions& opt,
                FlattenResult& r) {
    std::vector<std::vector<std::pair<int, double>>> ring(t.size());
    for (const Spring& s : springs) {
        ring[s.a].push_back({s.b, s.rest});
        ring[s.b].push_back({s.a, s.rest});
    }
    const int maxSweeps = opt.maxIterations > 0 ? opt.maxIterations : 20000;
    double E = energyOf(springs, t);
    const double floorE = 1e-26 * static_cast<double>(springs.size());
    for (int sweep = 0; sweep < maxSweeps; ++sweep) {
        for (std::size_t i = 0; i < t.size(); ++i) {
            if (ring[i].empty()) continue;
            Eigen::Vector2d sum = Eigen::Vector2d::Zero();
            double wsum = 0.0;
            for (const auto& [j, L] : ring[i]) {
                const Eigen::Vector2d d = t[i] - t[j];
                const double len = d.norm();
                const double w = 1.0 / (L * L);
                sum += w * (len > 0.0 ? Eigen::Vector2d(t[j] + L * d / len) : t[j]);
                wsum += w;
            }
            t[i] = sum / wsum;
        }
        const double En = energyOf(springs, t);
        r.iterations = sweep + 1;
        const double decrease = E - En;
        E = En;
        if (E <= floorE || decrease <= opt.tolerance * E) {
            r.converged = true;
            break;
        }
    }
    r.energy = E;
}

int countFlipped(const FlattenResult& r, const std::vector<Eigen::Vector2d>& t, double orientation) {
    int folds = 0;
    for (int j = 0; j < r.cellsV; ++j)
        for (int i = 0; i < r.cellsU; ++i) {
            if (!r.activeCell[j * r.cellsU + i]) continue;
            const Eigen::Vector2d q[4] = {t[r.weld[vid(r, i, j)]], t[r.weld[vid(r, i + 1, j)]],
                                          t[r.weld[vid(r, i + 1, j + 1)]], t[r.weld[vid(r, i, j + 1)]]};
            double area = 0.0, perimeter2 = 0.0;
            for (int k = 0; k < 4; ++k) {
                const Eigen::Vector2d &a = q[k], &b = q[(k + 1) % 4];
                area += (a - q[0]).x() * (b - q[0]).y() - (a - q[0]).y() * (b - q[0]).x();
                perimeter2 += (b - a).squaredNorm();
            }
            // A cell collapsed at a pole has (nearly) zero area: only a clear sign counts as a flip.
            if (orientation * area < -1e-12 * perimeter2) ++folds;
        }
    return folds;
}

}  // namespace

int autoGridCells(const NurbsSurface& s, int requested, bool alongU) {
    if (requested > 0) return std::min(requested, 512);
    const int count = alongU ? s.countU : s.countV;
    return std::clamp(count + 4, 16, 128);
}

FlattenResult flattenPatch(const Patch& patch, const FlattenOptions& opt) {
    const auto start = std::chrono::steady_clock::now();
    FlattenResult r;
    sampleGrid(patch, opt, r);
    const std::vector<Spring> springs = buildSprings(r, opt.diagonals, opt.zeroLength, &r.droppedSprings);
    r.springs = static_cast<int>(springs.size());
    std::vector<Eigen::Vector2d> t = startParameterisation(r);
    if (opt.solver == FlattenSolver::Newton) t = conformalStart(r, springs, t);
    // A reversed patch is seen from the other side: mirror, so the chart is counter-clockwise from there.
    r.orientation = patch.reversed ? -1.0 : 1.0;
    if (patch.reversed)
        for (auto& q : t) q.x() = -q.x();
    r.startEnergy = energyOf(springs, t);
    if (opt.solver == FlattenSolver::Paper)
        solvePaper(springs, t, opt, r);
    else
        solveNewton(springs, t, opt, r, r.orientation);
    for (std::size_t v = 0; v < t.size(); ++v) t[v] = t[r.weld[v]];  // welded vertices take their point's place
    r.flat = std::move(t);
    r.foldovers = countFlipped(r, r.flat, r.orientation);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

std::vector<FlattenResult> flattenModel(const Model& model, const FlattenOptions& options, RunContext* context) {
    validateOrThrow(model);
    std::vector<FlattenResult> out(model.patches.size());
    parallelFor(static_cast<int>(model.patches.size()), context ? context->threads() : 0, context, [&](int i) {
        out[i] = flattenPatch(model.patches[i], options);
        if (context) context->advance();
    });
    return out;
}

double springEnergy(const FlattenResult& network, const std::vector<Eigen::Vector2d>& flat, Diagonals diagonals,
                    double zeroLength) {
    return energyOf(buildSprings(network, diagonals, zeroLength, nullptr), flat);
}

}  // namespace nurbs_atlas
