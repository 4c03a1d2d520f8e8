#include "nurbs_atlas/flatten.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <array>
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

/// The diagonal of the active vertices' 3D box.
double activeDiagonal(const FlattenResult& r) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    for (std::size_t k = 0; k < r.points.size(); ++k)
        if (r.active[k]) {
            lo = lo.cwiseMin(r.points[k]);
            hi = hi.cwiseMax(r.points[k]);
        }
    return std::max((hi - lo).norm(), 1e-300);
}

/// The rest length below which a spring counts as zero (a pole, a collapsed edge):
/// `zeroLength` × the diagonal of the active vertices' box.
double zeroRestLength(const FlattenResult& r, double zeroLength) { return zeroLength * activeDiagonal(r); }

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

/// Grid over the domain, or over the outer trim loop's bounding box; active cells.
void sampleGrid(const Patch& patch, const FlattenOptions& opt, FlattenResult& r) {
    const NurbsSurface& s = patch.surface;
    r.cellsU = autoGridCells(s, opt.gridCells, true);
    r.cellsV = autoGridCells(s, opt.gridCells, false);
    const auto polys = trimPolygons(patch);
    const auto [du, dv] = keptDomain(patch, polys);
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
    // lid-knob patches (20–23) stopped fold-free at energy 14.4 (2.9 with two folds at the pole);
    // welded, 3.45 without a fold, for Newton and the paper solver alike.
    const double minRest = zeroRestLength(r, opt.zeroLength);
    detail::UnionFind weld(static_cast<int>(r.params.size()));
    // Only where the patch turns around the pole by at most kWeldPoleAngle (the
    // teapot's lid knob and bottom: a quarter turn). Around a wider pole (Blender's sphere, a dome of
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

/// A grid cell and the triangles at its corners (a corner with its two neighbours):
/// a cell keeps its orientation and stays convex exactly while all four keep a
/// positive area. (The quad's own area, half the cross product of its diagonals,
/// stays positive through a bow-tie or a zig-zag of folded triangles: on Blender's
/// sphere the solver crumpled the equator that way, and the texture fit folded.)
struct Cell {
    int v[4];        ///< corners (welded), counter-clockwise in (u,v)
    double area[4];  ///< 3D area of the triangle at each corner; 0 where it collapses (a pole)
};

/// The fold barrier (IPC's, Li et al. 2020) on a corner triangle's relative area a:
/// zero for a ≥ kBarrierArea, growing without bound as a → 0, twice continuously
/// differentiable. Returns b(a), b'(a), b''(a); b = ∞ for a ≤ 0.
///
/// It acts from half the 3D area down, so it is a guard of the texture's quality
/// as much as of its orientation: a triangle squeezed far below that is a spot the
/// texture NURBS (the patch's own spline space) cannot follow. With the barrier
/// acting only near collapse (from 5 %), fold-free Newton reached lower spring
/// energies, but the fitted textures of teapot spout patches and of Blender's
/// sphere folded (L∞ in the thousands); from 0.4 to 0.7 all are fold-free, and 0.5
/// cut the spout's L∞ from 31 to 1.4 against a result stopped at the flip.
constexpr double kBarrierArea = 0.5;
/// Its weight against the spring energy, whose terms are squared relative strains.
constexpr double kBarrierWeight = 1.0;
/// After a try of the true Hessian that neither was positive definite nor gave a
/// winning curvature step, the next try waits 1, then 2 steps (at most kMaxBackoff).
constexpr int kMaxBackoff = 2;
/// After a full step with a positive definite true Hessian that gained less than
/// this fraction of the energy, the next steps reuse its factorisation for as long
/// as their full step passes the line search.
constexpr double kChordDecrease = 1e-6;
/// The Levenberg term of a true-Hessian step, relative to the mean diagonal.
constexpr double kFullDamping = 1e-6;
Eigen::Vector3d barrierOf(double a) {
    if (a >= kBarrierArea) return Eigen::Vector3d::Zero();
    if (!(a > 0.0)) return Eigen::Vector3d(INFINITY, 0.0, 0.0);
    const double d = a - kBarrierArea, l = std::log(a / kBarrierArea);
    return kBarrierWeight * Eigen::Vector3d(-d * d * l, -2.0 * d * l - d * d / a, -2.0 * l - 4.0 * d / a + d * d / (a * a));
}

/// The patch's systems are factorised in this order, fixed by Eigen's AMD on the
/// vertex graph once per patch (each vertex's two unknowns kept together: half the
/// graph a scalar ordering sees, the same kind of fill), and assembled already in
/// it, so no factorisation has to permute its matrix again.
using Ldlt = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper, Eigen::NaturalOrdering<int>>;

/// The unknowns of a patch's spring network and the fixed sparsity pattern of its
/// systems (the springs' vertex pairs and every cell's corner pairs), shared by the
/// conformal start and Newton: one symbolic factorisation per patch. A system is
/// assembled by adding into value slots laid out once, with no triplets, sorting or
/// allocation per solve.
struct Network {
    std::vector<int> index;        ///< grid vertex → unknown vertex, in elimination order (−1: in no spring)
    std::vector<int> verts;        ///< unknown vertex → grid vertex
    std::vector<int> springOrder;  ///< the unknown vertices in the order the springs first name them
    int n = 0;
    std::vector<Cell> cells;  ///< active cells whose corners are all unknowns
    /// Per cell: (p·8 + q, slot) for each entry of its local 8×8 Hessian (corner
    /// unknowns in the order of Cell::v) that lands in the stored triangle.
    std::vector<std::vector<std::pair<int, int>>> cellScatter;
    std::vector<std::array<int, 8>> cellDofs;
    Eigen::SparseMatrix<double> H;  ///< upper triangle
    std::vector<int> diagonal;      ///< slot of (k, k)
    Ldlt ldlt;                      ///< symbolic factorisation of H's pattern

    /// Position of (row, col) or (col, row) in H's values; the entry must be in the pattern.
    int slot(int row, int col) const {
        if (row > col) std::swap(row, col);
        const int* begin = H.innerIndexPtr() + H.outerIndexPtr()[col];
        const int* end = H.innerIndexPtr() + H.outerIndexPtr()[col + 1];
        return static_cast<int>(std::lower_bound(begin, end, row) - H.innerIndexPtr());
    }
};

/// The signed area of corner triangle k in the flattening relative to its 3D area
/// (positive: the orientation of (u,v), or its mirror for a reversed patch).
double cornerArea(const Cell& c, int k, const std::vector<Eigen::Vector2d>& t, double orientation) {
    const Eigen::Vector2d p = t[c.v[k]], d1 = t[c.v[(k + 1) % 4]] - p, d2 = t[c.v[(k + 3) % 4]] - p;
    return orientation * 0.5 * (d1.x() * d2.y() - d1.y() * d2.x()) / c.area[k];
}

/// The active cells whose corners are all in the network (index ≥ 0), with the 3D
/// areas of their corner triangles; a corner collapsed at a pole gets area 0.
std::vector<Cell> networkCells(const FlattenResult& r, const std::vector<int>& index) {
    // Below 1e-12 of the box's diagonal squared a corner is a pole's: its area is
    // rounding (1e-16 of it at the teapot's lid knob), not a shape to keep.
    const double diagonal = activeDiagonal(r), minArea = 1e-12 * diagonal * diagonal;
    std::vector<Cell> cells;
    for (int j = 0; j < r.cellsV; ++j)
        for (int i = 0; i < r.cellsU; ++i) {
            if (!r.activeCell[j * r.cellsU + i]) continue;
            Cell c{{r.weld[vid(r, i, j)], r.weld[vid(r, i + 1, j)], r.weld[vid(r, i + 1, j + 1)], r.weld[vid(r, i, j + 1)]}, {}};
            if (std::any_of(std::begin(c.v), std::end(c.v), [&](int v) { return index[v] < 0; })) continue;
            for (int k = 0; k < 4; ++k) {
                const Eigen::Vector3d p = r.points[c.v[k]];
                c.area[k] = 0.5 * (r.points[c.v[(k + 1) % 4]] - p).cross(r.points[c.v[(k + 3) % 4]] - p).norm();
                if (!(c.area[k] > minArea)) c.area[k] = 0.0;
            }
            cells.push_back(c);
        }
    return cells;
}

/// The (cell, corner) pairs that fold prevention keeps positive: every corner triangle
/// with a 3D area that starts with positive area in `t`.
std::vector<std::pair<int, int>> guardedCorners(const std::vector<Cell>& cells, const std::vector<Eigen::Vector2d>& t,
                                                double orientation) {
    std::vector<std::pair<int, int>> guarded;
    for (std::size_t k = 0; k < cells.size(); ++k)
        for (int c = 0; c < 4; ++c)
            if (cells[k].area[c] > 0.0 && cornerArea(cells[k], c, t, orientation) > 0.0)
                guarded.push_back({static_cast<int>(k), c});
    return guarded;
}

void buildNetwork(const FlattenResult& r, const std::vector<Spring>& springs, Network& net) {
    std::vector<int> first(r.points.size(), -1);
    for (const Spring& s : springs)
        for (int v : {s.a, s.b})
            if (first[v] < 0) {
                first[v] = static_cast<int>(net.springOrder.size());
                net.springOrder.push_back(v);
            }
    const int n = net.n = static_cast<int>(net.springOrder.size());
    if (n == 0) return;
    net.cells = networkCells(r, first);
    // The vertex pairs the systems couple (springs, and all corners of a cell), each
    // once, as (smaller, larger) first-named index.
    std::vector<std::pair<int, int>> pairs;
    pairs.reserve(springs.size() + 6 * net.cells.size());
    auto couple = [&](int a, int b) {
        if (a != b) pairs.push_back(std::minmax(first[a], first[b]));
    };
    for (const Spring& s : springs) couple(s.a, s.b);
    for (const Cell& c : net.cells)
        for (int k = 0; k < 4; ++k)
            for (int l = 0; l < k; ++l) couple(c.v[k], c.v[l]);
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    {
        std::vector<Eigen::Triplet<double>> graph;
        graph.reserve(2 * pairs.size() + n);
        for (int k = 0; k < n; ++k) graph.emplace_back(k, k, 1.0);
        for (auto [a, b] : pairs) {
            graph.emplace_back(a, b, 1.0);
            graph.emplace_back(b, a, 1.0);
        }
        Eigen::SparseMatrix<double> G(n, n);
        G.setFromTriplets(graph.begin(), graph.end());
        Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> order;  // position k eliminates order(k)
        Eigen::AMDOrdering<int>()(G, order);
        net.index.assign(r.points.size(), -1);
        net.verts.resize(n);
        for (int k = 0; k < n; ++k) {
            net.verts[k] = net.springOrder[order.indices()(k)];
            net.index[net.verts[k]] = k;
        }
    }
    std::vector<Eigen::Triplet<double>> pattern;
    pattern.reserve(4 * pairs.size() + 3 * n);
    auto pair = [&](int a, int b) {  // the upper entries of the 2×2 block (a, b)
        if (a > b) std::swap(a, b);
        for (int x = 0; x < 2; ++x)
            for (int y = 0; y < 2; ++y)
                if (2 * a + x <= 2 * b + y) pattern.emplace_back(2 * a + x, 2 * b + y, 0.0);
    };
    for (int k = 0; k < n; ++k) pair(k, k);
    for (auto [a, b] : pairs) pair(net.index[net.springOrder[a]], net.index[net.springOrder[b]]);
    net.H.resize(2 * n, 2 * n);
    net.H.setFromTriplets(pattern.begin(), pattern.end());
    net.H.makeCompressed();
    net.diagonal.resize(2 * n);
    for (int k = 0; k < 2 * n; ++k) net.diagonal[k] = net.slot(k, k);
    net.cellScatter.resize(net.cells.size());
    net.cellDofs.resize(net.cells.size());
    for (std::size_t k = 0; k < net.cells.size(); ++k) {
        auto& dofs = net.cellDofs[k];
        net.cellScatter[k].reserve(36);
        for (int c = 0; c < 4; ++c)
            for (int x = 0; x < 2; ++x) dofs[2 * c + x] = 2 * net.index[net.cells[k].v[c]] + x;
        for (int p = 0; p < 8; ++p)
            for (int q = 0; q < 8; ++q)
                if (dofs[p] <= dofs[q]) net.cellScatter[k].push_back({p * 8 + q, net.slot(dofs[p], dofs[q])});
    }
    net.ldlt.analyzePattern(net.H);
}

/// Least-squares conformal map of the grid triangles (Lévy et al. 2002), two
/// far-apart vertices pinned, then scaled to the spring rest lengths: a start
/// without the error build-up of Fig. 3's growth on strongly non-uniform grids.
/// Counter-clockwise in (u,v) order, like the surface seen along S_u × S_v.
/// Its normal matrix MᵀM is assembled straight into the network's pattern (each
/// cell's two triangles (0,1,2) and (0,2,3) as one local 8×8 block).
std::vector<Eigen::Vector2d> conformalStart(const FlattenResult& r, const std::vector<Spring>& springs, Network& net,
                                            const std::vector<Eigen::Vector2d>& fallback) {
    const int n = net.n;
    if (n < 3) return fallback;
    const std::vector<int>& verts = net.verts;
    // Pins: the two active vertices farthest apart among the corners of the active set
    // (the first and last vertex the springs name, and two between).
    const std::vector<int>& named = net.springOrder;
    int a = named.front(), b = named.back();
    {
        double best = -1.0;
        const int cand[4] = {named.front(), named.back(), named[n / 4], named[3 * n / 4]};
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
    // Edges shorter than the springs' zero length are collapsed (a pole), whatever
    // rounding left of them: a pole row evaluated at a large coordinate offset is
    // 1e-15 long, not 0, and must not enter the system with weight 1/sqrt(area).
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const auto& p : r.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const double minEdge = 1e-9 * (hi - lo).norm();
    double* values = net.H.valuePtr();
    std::fill(values, values + net.H.nonZeros(), 0.0);
    bool any = false;
    for (std::size_t k = 0; k < net.cells.size(); ++k) {
        const Cell& c = net.cells[k];
        Eigen::Matrix<double, 8, 8> local = Eigen::Matrix<double, 8, 8>::Zero();
        bool used = false;
        for (const std::array<int, 3>& tri : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}}) {
            const int id[3] = {c.v[tri[0]], c.v[tri[1]], c.v[tri[2]]};
            const Eigen::Vector3d e1 = r.points[id[1]] - r.points[id[0]], e2 = r.points[id[2]] - r.points[id[0]];
            if (e1.norm() <= minEdge || e2.norm() <= minEdge || (e2 - e1).norm() <= minEdge) continue;  // a pole
            const double area2 = e1.cross(e2).norm();
            if (!(area2 > 1e-14 * (e1.squaredNorm() + e2.squaredNorm()))) continue;  // degenerate
            const double l1 = e1.norm();
            const Eigen::Vector2d q[3] = {{0.0, 0.0}, {l1, 0.0}, {e2.dot(e1) / l1, area2 / l1}};
            const double scale = 1.0 / std::sqrt(area2);
            // Two rows (real and imaginary part) over the triangle's six local dofs:
            // W_j = (x_{j+2} − x_{j+1}) + i (y_{j+2} − y_{j+1}); Re: a u − b v, Im: b u + a v.
            Eigen::Matrix<double, 2, 8> rows = Eigen::Matrix<double, 2, 8>::Zero();
            for (int j = 0; j < 3; ++j) {
                const Eigen::Vector2d w = scale * (q[(j + 2) % 3] - q[(j + 1) % 3]);
                const int col = 2 * tri[j];
                rows(0, col) += w.x();
                rows(0, col + 1) -= w.y();
                rows(1, col) += w.y();
                rows(1, col + 1) += w.x();
            }
            local.noalias() += rows.transpose() * rows;
            used = true;
        }
        if (!used) continue;
        any = true;
        for (const auto& [entry, slot] : net.cellScatter[k]) values[slot] += local(entry / 8, entry % 8);
    }
    if (!any) return fallback;
    double meanDiag = 0.0;
    for (int k = 0; k < 2 * n; ++k) meanDiag += values[net.diagonal[k]];
    meanDiag /= 2 * n;
    // Pins as heavy soft constraints keep the system one sparse Cholesky solve.
    const double big = 1e8 * meanDiag;
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * n);
    // Vertices only in degenerate triangles (the far end of a pole row) have no row:
    // a faint pull towards the fallback start keeps the system definite.
    const double faint = 1e-9 * meanDiag;
    for (int k = 0; k < n; ++k)
        for (int c = 0; c < 2; ++c) {
            values[net.diagonal[2 * k + c]] += faint;
            rhs(2 * k + c) = faint * fallback[verts[k]][c];
        }
    const int ia = net.index[a], ib = net.index[b];
    for (int k : {2 * ia, 2 * ia + 1, 2 * ib, 2 * ib + 1}) values[net.diagonal[k]] += big;
    rhs(2 * ia) += big * fallback[a].x();
    rhs(2 * ia + 1) += big * fallback[a].y();
    const Eigen::Vector2d toB = fallback[b] - fallback[a];
    const Eigen::Vector2d pinB = fallback[a] + (toB.norm() > 0.0 ? Eigen::Vector2d(toB / toB.norm() * pinDist)
                                                                 : Eigen::Vector2d(pinDist, 0.0));
    rhs(2 * ib) += big * pinB.x();
    rhs(2 * ib + 1) += big * pinB.y();
    net.ldlt.factorize(net.H);
    if (net.ldlt.info() != Eigen::Success) return fallback;
    const Eigen::VectorXd x = net.ldlt.solve(rhs);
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

/// Adds the barrier of corner triangle `corner` of cell k where it is close to
/// collapse: b'(a) ∇a to the gradient, b''(a) ∇a ∇aᵀ (positive semi-definite) to the
/// projected Hessian's values, and b'(a) ∇²a (indefinite; a is bilinear in the edges
/// d1 = q_{k+1} − q_k and d2 = q_{k−1} − q_k) to the true Hessian's extra part only.
/// Returns the trace it added to the projected Hessian.
double addBarrier(const Network& net, int k, int corner, const std::vector<Eigen::Vector2d>& t, double orientation,
                  Eigen::VectorXd& g, std::vector<double>& projected, std::vector<double>& negative) {
    const Cell& c = net.cells[k];
    const double a = cornerArea(c, corner, t, orientation);
    if (a >= kBarrierArea) return 0.0;
    const Eigen::Vector3d b = barrierOf(a);
    const int next = (corner + 1) % 4, prev = (corner + 3) % 4;
    const Eigen::Vector2d d1 = t[c.v[next]] - t[c.v[corner]], d2 = t[c.v[prev]] - t[c.v[corner]];
    const double s = orientation * 0.5 / c.area[corner];
    const Eigen::Vector2d g1 = s * Eigen::Vector2d(d2.y(), -d2.x()), g2 = s * Eigen::Vector2d(-d1.y(), d1.x());
    int in1[4] = {0, 0, 0, 0}, in2[4] = {0, 0, 0, 0};  // each cell corner's sign in d1, d2
    in1[corner] = in2[corner] = -1;
    in1[next] = in2[prev] = 1;
    Eigen::Matrix<double, 8, 1> grad;
    for (int p = 0; p < 4; ++p) grad.segment<2>(2 * p) = in1[p] * g1 + in2[p] * g2;
    const auto& dofs = net.cellDofs[k];
    for (int e = 0; e < 8; ++e) g(dofs[e]) += b.y() * grad(e);
    Eigen::Matrix<double, 8, 8> second = Eigen::Matrix<double, 8, 8>::Zero();
    Eigen::Matrix2d M;  // ∂²a / ∂d1 ∂d2
    M << 0.0, s, -s, 0.0;
    for (int p = 0; p < 4; ++p)
        for (int q = 0; q < 4; ++q)
            if (in1[p] * in2[q] != 0) {
                second.block<2, 2>(2 * p, 2 * q) += in1[p] * in2[q] * M;
                second.block<2, 2>(2 * q, 2 * p) += in1[p] * in2[q] * M.transpose();
            }
    const Eigen::Matrix<double, 8, 8> outer = b.z() * grad * grad.transpose();
    for (const auto& [entry, slot] : net.cellScatter[k]) {
        projected[slot] += outer(entry / 8, entry % 8);
        negative[slot] += b.y() * second(entry / 8, entry % 8);
    }
    return outer.trace();
}

/// Newton's method on E = Σ (‖t_a − t_b‖ / L − 1)², plus with fold prevention the
/// fold barrier on every cell corner triangle that starts positively oriented.
///
/// From the second step on, a step first factorises the true Hessian and takes it
/// where it is positive definite: near a minimum this converges quadratically
/// (the teapot's rim: 7 steps instead of 21). Elsewhere it takes the projected
/// Hessian, with the curvature across compressed springs (negative) and the
/// barrier's indefinite part dropped, so the system is positive semi-definite,
/// plus a small Levenberg term for the rigid-motion gauge. Where the true Hessian
/// is indefinite, its LDLᵀ also gives a direction of negative curvature
/// (Lᵀ x = e_k for the most negative pivot D_k): near a saddle, where the
/// projected step barely moves (a plateau of 20 steps on the teapot's spout), the
/// better of the two steps is taken. A try of the true Hessian that helps neither
/// way is not repeated for the next 1–2 steps (kMaxBackoff).
///
/// With the barrier the solver sees a collapsing cell coming and slides along
/// instead of stopping against it; a step can never flip a guarded triangle, whose
/// barrier is infinite there. The energy reported is the springs' alone.
class NewtonSolver {
public:
    NewtonSolver(const std::vector<Spring>& springs, Network& net, std::vector<Eigen::Vector2d>& t,
                 const FlattenOptions& opt, double orientation)
        : springs_(springs), net_(net), t_(t), opt_(opt), orientation_(orientation), n_(net.n), index_(net.index),
          guarded_(opt.preventFoldovers ? guardedCorners(net.cells, t, orientation) : std::vector<std::pair<int, int>>{}),
          projected_(net.H.nonZeros()), negative_(net.H.nonZeros()), g_(2 * n_), step_(2 * n_), curvature_(2 * n_),
          trial_(t.size()) {
        // Per spring: the slots of its a-a block (00, 01, 11), b-b block, and a-b block
        // (00, 01, 10, 11). A spring's 2×2 blocks are symmetric, so which of (a, b) and
        // (b, a) is stored does not matter.
        slots_.resize(springs.size());
        for (std::size_t k = 0; k < springs.size(); ++k) {
            const int ia = 2 * index_[springs[k].a], ib = 2 * index_[springs[k].b];
            Slots& q = slots_[k];
            q.aa[0] = net.slot(ia, ia), q.aa[1] = net.slot(ia, ia + 1), q.aa[2] = net.slot(ia + 1, ia + 1);
            q.bb[0] = net.slot(ib, ib), q.bb[1] = net.slot(ib, ib + 1), q.bb[2] = net.slot(ib + 1, ib + 1);
            for (int x = 0; x < 2; ++x)
                for (int y = 0; y < 2; ++y) q.ab[2 * x + y] = net.slot(ia + x, ib + y);
        }
        E_ = energy(t);
        floorE_ = 1e-26 * static_cast<double>(springs.size());
        for (const Spring& s : springs) meanRest_ += s.rest / static_cast<double>(springs.size());
    }

    void run(FlattenResult& r) {
        const int maxIt = opt_.maxIterations > 0 ? opt_.maxIterations : 100;
        int waitFull = 0, backoff = 1;
        bool chord = false;  // the LDLᵀ holds the true Hessian's factorisation from the last, full step
        for (int it = 0; it < maxIt; ++it) {
            if (E_ <= floorE_) {
                r.converged = true;
                break;
            }
            const double diagSum = assemble();
            const double Ebefore = E_;
            if (chord) {
                const Chord c = chordStep();
                if (c == Chord::Converged) {
                    r.converged = true;
                    break;
                }
                if (c == Chord::Taken) {
                    r.iterations = it + 1;
                    if (Ebefore - E_ <= opt_.tolerance * E_) {
                        r.converged = true;
                        break;
                    }
                    continue;
                }
                chord = false;
            }
            bool full = false, haveCurvature = false, fullStep = false;
            const bool tryFull = it > 0 && waitFull == 0;
            if (waitFull > 0) --waitFull;
            if (tryFull) factorTrue(diagSum, full, haveCurvature);
            bool accepted = projectedStep(full, diagSum, fullStep);
            bool curvatureWon = false;
            if (haveCurvature && curvatureStep(Ebefore)) {
                curvatureWon = accepted = true;
                fullStep = false;
            }
            if (tryFull) {
                if (full || curvatureWon) {
                    backoff = 1;
                } else {
                    waitFull = backoff;
                    backoff = std::min(2 * backoff, kMaxBackoff);
                }
            }
            if (!accepted) {
                r.converged = true;  // no descent direction left: a stationary point to working precision
                break;
            }
            r.iterations = it + 1;
            lambdaScale_ = std::max(lambdaScale_ * 0.1, 1e-12);
            if (Ebefore - E_ <= opt_.tolerance * E_) {
                r.converged = true;
                break;
            }
            chord = fullStep && Ebefore - E_ <= kChordDecrease * E_;
        }
        r.energy = energyOf(springs_, t_);
    }

private:
    struct Slots {
        int aa[3], bb[3], ab[4];
    };
    enum class Chord { Converged, Taken, Refused };

    /// The springs' energy and the barrier's.
    double energy(const std::vector<Eigen::Vector2d>& x) const {
        double e = energyOf(springs_, x);
        for (const auto& [k, c] : guarded_) e += barrierOf(cornerArea(net_.cells[k], c, x, orientation_)).x();
        return e;
    }

    /// The energy at `from` moved by alpha × dir, which is left in trial_.
    double moved(const std::vector<Eigen::Vector2d>& from, const Eigen::VectorXd& dir, double alpha) {
        for (std::size_t v = 0; v < t_.size(); ++v)
            trial_[v] = index_[v] >= 0 ? Eigen::Vector2d(from[v] + alpha * dir.segment<2>(2 * index_[v])) : from[v];
        return energy(trial_);
    }

    /// The gradient g_ and the Hessian's parts at t_: projected_ (positive semi-definite)
    /// and negative_ (the curvature across compressed springs, the barrier's indefinite
    /// part), in the slots of H. Returns the sum of the projected diagonal.
    double assemble() {
        std::fill(projected_.begin(), projected_.end(), 0.0);
        std::fill(negative_.begin(), negative_.end(), 0.0);
        g_.setZero();
        double diagSum = 0.0;
        for (std::size_t k = 0; k < springs_.size(); ++k) {
            const Spring& s = springs_[k];
            const Eigen::Vector2d d = t_[s.a] - t_[s.b];
            const double len = d.norm();
            const double res = len / s.rest - 1.0;
            Eigen::Matrix2d B, across = Eigen::Matrix2d::Zero();
            if (len > 1e-14 * s.rest) {
                const Eigen::Vector2d dh = d / len;
                const Eigen::Vector2d grad = 2.0 * res * dh / s.rest;
                g_.segment<2>(2 * index_[s.a]) += grad;
                g_.segment<2>(2 * index_[s.b]) -= grad;
                const Eigen::Matrix2d P = dh * dh.transpose();
                B = 2.0 / (s.rest * s.rest) * P;
                across = 2.0 * res / (s.rest * len) * (Eigen::Matrix2d::Identity() - P);
                if (res > 0.0) B += across;
            } else {
                B = 2.0 / (s.rest * s.rest) * Eigen::Matrix2d::Identity();
            }
            diagSum += 2.0 * B.trace();
            const Slots& q = slots_[k];
            auto add = [&q](std::vector<double>& to, const Eigen::Matrix2d& M) {
                const double distinct[3] = {M(0, 0), M(0, 1), M(1, 1)};
                for (int e = 0; e < 3; ++e) {
                    to[q.aa[e]] += distinct[e];
                    to[q.bb[e]] += distinct[e];
                }
                for (int x = 0; x < 2; ++x)
                    for (int y = 0; y < 2; ++y) to[q.ab[2 * x + y]] -= M(x, y);
            };
            add(projected_, B);
            if (res < 0.0) add(negative_, across);
        }
        for (const auto& [k, corner] : guarded_)
            diagSum += addBarrier(net_, k, corner, t_, orientation_, g_, projected_, negative_);
        return diagSum;
    }

    /// Close to a minimum the last factorisation of the true Hessian still serves: a full
    /// step with it (simplified Newton) costs a solve, not a factorisation. On the teapot it
    /// is mostly the last step, which only confirms convergence.
    Chord chordStep() {
        step_ = -net_.ldlt.solve(g_);
        const double slope = g_.dot(step_);
        if (slope <= 0.0 && -0.5 * slope <= opt_.tolerance * E_) {
            // Its predicted gain (half the Newton decrement) is below the tolerance:
            // converged, where the energy's rounding would make any line search fail.
            return Chord::Converged;
        }
        const double Et = slope < 0.0 ? moved(t_, step_, 1.0) : INFINITY;
        if (!(Et <= E_ + 1e-4 * slope)) return Chord::Refused;
        t_.swap(trial_);
        E_ = Et;
        return Chord::Taken;
    }

    /// Factorises the true Hessian: `full` where it is positive definite; where it is
    /// indefinite, a direction of negative curvature (curvature_, `haveCurvature`) from the
    /// most negative pivot, and t_ kept in before_ to search along it from.
    void factorTrue(double diagSum, bool& full, bool& haveCurvature) {
        Eigen::SparseMatrix<double>& H = net_.H;
        Ldlt& ldlt = net_.ldlt;
        std::copy(projected_.begin(), projected_.end(), H.valuePtr());
        for (std::size_t k = 0; k < negative_.size(); ++k) H.valuePtr()[k] += negative_[k];
        // A Levenberg term well above rounding: the rigid motions are exact null modes,
        // and at 1e-12 their pivots came out slightly negative near convergence, so the
        // true Hessian was refused there and the steps fell back to linear convergence.
        for (int k = 0; k < 2 * n_; ++k) H.valuePtr()[net_.diagonal[k]] += kFullDamping * diagSum / (2.0 * n_);
        ldlt.factorize(H);
        if (ldlt.info() != Eigen::Success) return;
        Eigen::Index k;
        const double dmin = ldlt.vectorD().minCoeff(&k);
        full = dmin > 0.0;
        if (dmin < -1e-9 * ldlt.vectorD().maxCoeff()) {
            Eigen::VectorXd y = Eigen::VectorXd::Unit(2 * n_, k);
            ldlt.matrixU().solveInPlace(y);  // no permutation: H is assembled in elimination order
            curvature_ = y;
            if (g_.dot(curvature_) > 0.0) curvature_ = -curvature_;
            haveCurvature = curvature_.allFinite();
            if (haveCurvature) before_ = t_;
        }
    }

    /// A step along the true Hessian's direction (where `full`, first) or the projected
    /// Hessian's with a Levenberg term raised until a backtracking line search finds descent;
    /// whether one was taken, and (`fullStep`) whether it was the true Hessian's whole step.
    bool projectedStep(bool full, double diagSum, bool& fullStep) {
        Eigen::SparseMatrix<double>& H = net_.H;
        Ldlt& ldlt = net_.ldlt;
        for (int attempt = 0; attempt < 8; ++attempt) {
            if (!full || attempt > 0) {
                std::copy(projected_.begin(), projected_.end(), H.valuePtr());
                for (int k = 0; k < 2 * n_; ++k) H.valuePtr()[net_.diagonal[k]] += lambdaScale_ * diagSum / (2.0 * n_);
                ldlt.factorize(H);
                if (ldlt.info() != Eigen::Success) {
                    lambdaScale_ *= 100.0;
                    continue;
                }
            }
            step_ = -ldlt.solve(g_);
            const double slope = g_.dot(step_);
            if (!(slope < 0.0)) {
                lambdaScale_ *= 100.0;
                continue;
            }
            double alpha = 1.0;
            for (int ls = 0; ls < 30; ++ls, alpha *= 0.5) {
                const double Et = moved(t_, step_, alpha);
                if (!(Et <= E_ + 1e-4 * alpha * slope)) continue;
                t_.swap(trial_);
                fullStep = full && attempt == 0 && ls == 0;
                E_ = Et;
                return true;
            }
            lambdaScale_ *= 100.0;
        }
        return false;
    }

    /// Along the curvature direction from where this step began: from a tenth of the mean
    /// spring length at the farthest-moving vertex, doubled while the energy falls (or halved
    /// until it falls below `Ebefore`); taken where it ends lower than the step taken.
    bool curvatureStep(double Ebefore) {
        double maxMove = 0.0;
        for (int v = 0; v < n_; ++v) maxMove = std::max(maxMove, curvature_.segment<2>(2 * v).norm());
        double alpha = 0.1 * meanRest_ / maxMove, bestE = moved(before_, curvature_, alpha), bestAlpha = alpha;
        if (bestE < Ebefore) {
            for (int m = 0; m < 12; ++m) {
                const double e = moved(before_, curvature_, 2.0 * bestAlpha);
                if (!(e < bestE)) break;
                bestE = e;
                bestAlpha *= 2.0;
            }
        } else {
            for (int m = 0; m < 12 && !(bestE < Ebefore); ++m) {
                bestAlpha *= 0.5;
                bestE = moved(before_, curvature_, bestAlpha);
            }
        }
        if (!(bestE < E_)) return false;
        moved(before_, curvature_, bestAlpha);
        t_.swap(trial_);
        E_ = bestE;
        return true;
    }

    const std::vector<Spring>& springs_;
    Network& net_;
    std::vector<Eigen::Vector2d>& t_;
    const FlattenOptions& opt_;
    const double orientation_;
    const int n_;
    const std::vector<int>& index_;
    const std::vector<std::pair<int, int>> guarded_;  ///< (cell, corner) under the barrier
    std::vector<Slots> slots_;
    std::vector<double> projected_, negative_;
    Eigen::VectorXd g_, step_, curvature_;
    double E_ = 0.0, lambdaScale_ = 1e-9, floorE_ = 0.0, meanRest_ = 0.0;
    std::vector<Eigen::Vector2d> trial_, before_;
};

void solveNewton(const std::vector<Spring>& springs, Network& net, std::vector<Eigen::Vector2d>& t,
                 const FlattenOptions& opt, FlattenResult& r, double orientation) {
    if (net.n == 0) {
        r.converged = true;
        return;
    }
    NewtonSolver(springs, net, t, opt, orientation).run(r);
}

/// The published solver: Gauss–Seidel over the vertices, each moved to the
/// minimiser of the majorised 1-ring energy Σ_j (‖t_i − t_j‖ − L_j)² / L_j²
/// (monotone, converges to a local minimum, slowly).
///
/// With fold prevention a move that would flip one of the vertex's corner triangles
/// (Cell) that started positively oriented is halved until it does not (up to 12
/// times, else the vertex stays): the 1-ring energy is convex along the move, so this keeps
/// the solver monotone. Without it this is the paper's solver exactly.
void solvePaper(const std::vector<Spring>& springs, std::vector<Eigen::Vector2d>& t, const FlattenOptions& opt,
                FlattenResult& r) {
    std::vector<std::vector<std::pair<int, double>>> ring(t.size());
    for (const Spring& s : springs) {
        ring[s.a].push_back({s.b, s.rest});
        ring[s.b].push_back({s.a, s.rest});
    }
    std::vector<Cell> cells;
    std::vector<std::pair<int, int>> guarded;          // (cell, corner) that start positive
    std::vector<std::vector<int>> guardsOf(t.size());  // per vertex: its entries in guarded
    if (opt.preventFoldovers) {
        std::vector<int> inNetwork(t.size(), -1);
        for (std::size_t v = 0; v < t.size(); ++v)
            if (!ring[v].empty()) inNetwork[v] = 0;
        cells = networkCells(r, inNetwork);
        guarded = guardedCorners(cells, t, r.orientation);
        for (std::size_t g = 0; g < guarded.size(); ++g) {
            const Cell& c = cells[guarded[g].first];
            const int k = guarded[g].second;
            for (int v : {c.v[k], c.v[(k + 1) % 4], c.v[(k + 3) % 4]}) guardsOf[v].push_back(static_cast<int>(g));
        }
    }
    auto keepsOrientation = [&](int v) {
        for (int g : guardsOf[v])
            if (!(cornerArea(cells[guarded[g].first], guarded[g].second, t, r.orientation) > 0.0)) return false;
        return true;
    };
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
            const Eigen::Vector2d from = t[i], to = sum / wsum;
            t[i] = to;
            if (guardsOf[i].empty()) continue;
            bool keeps = keepsOrientation(static_cast<int>(i));
            for (int k = 0; k < 12 && !keeps; ++k) {
                t[i] = from + std::ldexp(1.0, -(k + 1)) * (to - from);
                keeps = keepsOrientation(static_cast<int>(i));
            }
            if (!keeps) t[i] = from;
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

namespace {

/// Every kept vertex of grid `r` where the flattening `coarse` of the same domain puts it:
/// bilinear within the coarse cell holding it, which must be kept. Empty if one is not.
std::vector<Eigen::Vector2d> interpolatedStart(const FlattenResult& coarse, const FlattenResult& r) {
    // A coarser flattening that folds would hand its folds on: fold prevention keeps what starts positive.
    if (coarse.foldovers > 0 || coarse.cellsU < 1 || coarse.cellsV < 1 || coarse.flat.size() != coarse.params.size()) return {};
    const Eigen::Vector2d lo = coarse.params.front(), hi = coarse.params.back();
    if (!(hi.x() > lo.x() && hi.y() > lo.y()) || (r.params.front() - lo).norm() > 1e-12 * (hi - lo).norm() ||
        (r.params.back() - hi).norm() > 1e-12 * (hi - lo).norm())
        return {};
    std::vector<Eigen::Vector2d> t(r.params.size(), Eigen::Vector2d::Zero());
    for (std::size_t v = 0; v < r.params.size(); ++v) {
        if (!r.active[v]) continue;
        const double x = (r.params[v].x() - lo.x()) / (hi.x() - lo.x()) * coarse.cellsU;
        const double y = (r.params[v].y() - lo.y()) / (hi.y() - lo.y()) * coarse.cellsV;
        // A vertex on a coarse grid line lies in the cells on either side: take a kept one.
        bool found = false;
        for (int di = 0; di < 2 && !found; ++di)
            for (int dj = 0; dj < 2 && !found; ++dj) {
                const int i = std::clamp(static_cast<int>(std::floor(x - 1e-9)) + di, 0, coarse.cellsU - 1);
                const int j = std::clamp(static_cast<int>(std::floor(y - 1e-9)) + dj, 0, coarse.cellsV - 1);
                if (!(x >= i - 1e-9 && x <= i + 1 + 1e-9 && y >= j - 1e-9 && y <= j + 1 + 1e-9)) continue;
                if (!coarse.activeCell[j * coarse.cellsU + i]) continue;
                const double a = std::clamp(x - i, 0.0, 1.0), b = std::clamp(y - j, 0.0, 1.0);
                t[v] = (1 - a) * (1 - b) * coarse.flat[vid(coarse, i, j)] + a * (1 - b) * coarse.flat[vid(coarse, i + 1, j)] +
                       (1 - a) * b * coarse.flat[vid(coarse, i, j + 1)] + a * b * coarse.flat[vid(coarse, i + 1, j + 1)];
                found = true;
            }
        if (!found) return {};
    }
    for (std::size_t v = 0; v < t.size(); ++v) t[v] = t[r.weld[v]];
    return t;
}

FlattenResult flattenPatchFrom(const Patch& patch, const FlattenOptions& opt, const FlattenResult* coarser) {
    const auto start = std::chrono::steady_clock::now();
    FlattenResult r;
    sampleGrid(patch, opt, r);
    const std::vector<Spring> springs = buildSprings(r, opt.diagonals, opt.zeroLength, &r.droppedSprings);
    r.springs = static_cast<int>(springs.size());
    r.orientation = patch.reversed ? -1.0 : 1.0;
    std::vector<Eigen::Vector2d> t;
    Network net;
    if (opt.solver == FlattenSolver::Newton) {
        buildNetwork(r, springs, net);
        if (coarser) t = interpolatedStart(*coarser, r);  // already oriented as the coarser one
    }
    if (t.empty()) {
        t = startParameterisation(r);
        if (opt.solver == FlattenSolver::Newton) t = conformalStart(r, springs, net, t);
        // A reversed patch is seen from the other side: mirror, so the chart is counter-clockwise from there.
        if (patch.reversed)
            for (auto& q : t) q.x() = -q.x();
    }
    r.startEnergy = energyOf(springs, t);
    if (opt.solver == FlattenSolver::Paper)
        solvePaper(springs, t, opt, r);
    else
        solveNewton(springs, net, t, opt, r, r.orientation);
    for (std::size_t v = 0; v < t.size(); ++v) t[v] = t[r.weld[v]];  // welded vertices take their point's place
    r.flat = std::move(t);
    r.foldovers = countFlipped(r, r.flat, r.orientation);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

}  // namespace

FlattenResult flattenPatch(const Patch& patch, const FlattenOptions& opt) { return flattenPatchFrom(patch, opt, nullptr); }

FlattenResult flattenPatch(const Patch& patch, const FlattenOptions& opt, const FlattenResult& coarser) {
    return flattenPatchFrom(patch, opt, &coarser);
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
