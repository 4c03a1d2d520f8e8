#include "nurbs_atlas/model.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "format.h"

#include "quadrature.h"

namespace nurbs_atlas {

using detail::num;

using detail::distinctKnots;
using detail::gaussLegendre;

namespace {

/// Two edges of a patch's trim polygons that cross (of one loop, not neighbours, or of
/// two loops): a bow-tie or a hole crossing the outline has no well-defined inside, so
/// the patch is refused (a CAD import skips the face with this reason). Twists within
/// `twist` of the crossing — a pcurve overshooting a corner by its tolerance, a tiny ear,
/// or two loops crossing in and out again at one spot — are the file's tolerance, not a
/// defect, and pass. Edges are bucketed on a grid, so the test is near linear.
std::optional<Problem> trimCrossing(const Patch& patch, double twist) {
    struct Seg {
        Eigen::Vector2d a, b;
        int loop, index, count;
    };
    std::vector<Seg> segs;
    std::vector<std::vector<Eigen::Vector2d>> polys = trimPolygons(patch);
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = -lo;
    for (std::size_t l = 0; l < polys.size(); ++l) {
        std::vector<Eigen::Vector2d>& poly = polys[l];
        if (poly.size() > 1 && (poly.front() - poly.back()).norm() == 0.0) poly.pop_back();
        const int m = static_cast<int>(poly.size());
        if (m < 3) continue;
        for (int i = 0; i < m; ++i) {
            segs.push_back({poly[i], poly[(i + 1) % m], static_cast<int>(l), i, m});
            lo = lo.cwiseMin(poly[i]);
            hi = hi.cwiseMax(poly[i]);
        }
    }
    if (segs.size() < 4) return std::nullopt;
    const int cells = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(segs.size()))));
    const Eigen::Vector2d size = (hi - lo).cwiseMax(Eigen::Vector2d::Constant(1e-300));
    auto cellOf = [&](double x, double lo0, double size0) {
        return std::clamp(static_cast<int>((x - lo0) / size0 * cells), 0, cells - 1);
    };
    std::vector<std::vector<int>> grid(static_cast<std::size_t>(cells) * cells);
    for (int k = 0; k < static_cast<int>(segs.size()); ++k) {
        const Seg& e = segs[k];
        const int x0 = cellOf(std::min(e.a.x(), e.b.x()), lo.x(), size.x()), x1 = cellOf(std::max(e.a.x(), e.b.x()), lo.x(), size.x());
        const int y0 = cellOf(std::min(e.a.y(), e.b.y()), lo.y(), size.y()), y1 = cellOf(std::max(e.a.y(), e.b.y()), lo.y(), size.y());
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) grid[static_cast<std::size_t>(y) * cells + x].push_back(k);
    }
    struct Crossing {
        int e, f;
        Eigen::Vector2d at;
    };
    std::vector<Crossing> found;
    auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
    for (const auto& cell : grid)
        for (std::size_t i = 0; i < cell.size(); ++i)
            for (std::size_t j = i + 1; j < cell.size(); ++j) {
                const int ie = std::min(cell[i], cell[j]), jf = std::max(cell[i], cell[j]);
                const Seg& e = segs[ie];
                const Seg& f = segs[jf];
                if (e.loop == f.loop) {
                    const int d = std::abs(e.index - f.index);
                    if (d <= 1 || d == e.count - 1) continue;  // neighbours share a vertex
                }
                const Eigen::Vector2d d1 = e.b - e.a, d2 = f.b - f.a, w = f.a - e.a;
                const double den = cross(d1, d2);
                if (den == 0.0) continue;
                const double t = cross(w, d2) / den, u = cross(w, d1) / den;
                constexpr double kInside = 1e-9;  // a proper crossing, not a touch at an end
                if (t > kInside && t < 1 - kInside && u > kInside && u < 1 - kInside) {
                    const Eigen::Vector2d at = e.a + t * d1;
                    // A pair of edges in several cells is found once: in the cell of the crossing.
                    const auto here = static_cast<std::size_t>(cellOf(at.y(), lo.y(), size.y())) * cells +
                                      cellOf(at.x(), lo.x(), size.x());
                    if (&grid[here] == &cell) found.push_back({ie, jf, at});
                }
            }
    for (const Crossing& c : found) {
        const Seg& e = segs[c.e];
        const Seg& f = segs[c.f];
        if (e.loop == f.loop) {
            // The loop splits at the crossing into the vertices e.index+1 .. f.index and the
            // rest: a part that stays within `twist` of the crossing is a tolerance ear.
            const auto& poly = polys[e.loop];
            double inner = 0.0, outer = 0.0;
            for (int k = 0; k < e.count; ++k) {
                const double d = (poly[k] - c.at).norm();
                if (k > e.index && k <= f.index) inner = std::max(inner, d);
                else outer = std::max(outer, d);
            }
            if (std::min(inner, outer) <= twist) continue;
        } else {
            // Two loops crossing out and in again within `twist`: the tolerance of a shared spot.
            bool paired = false;
            for (const Crossing& o : found)
                if (&o != &c && segs[o.e].loop == e.loop && segs[o.f].loop == f.loop && (o.at - c.at).norm() <= twist)
                    paired = true;
            if (paired) continue;
        }
        std::ostringstream where;
        where << "(" << num(c.at.x()) << ", " << num(c.at.y()) << ")";
        return Problem{-1, {}, "trims[" + std::to_string(e.loop) + "]",
                       "a simple loop (no two of its edges cross, nor another loop's)",
                       (e.loop == f.loop ? "its edges cross at " : "it crosses trims[" + std::to_string(f.loop) + "] at ") +
                           where.str()};
    }
    return std::nullopt;
}

std::string pt(const Eigen::Vector2d& p) { return "(" + num(p.x()) + ", " + num(p.y()) + ")"; }

}  // namespace

double surfaceArea(const NurbsSurface& s, int n) {
    std::vector<double> gx, gw;
    gaussLegendre(n, gx, gw);
    const auto ku = distinctKnots(s.knotsU, s.orderU, s.countU);
    const auto kv = distinctKnots(s.knotsV, s.orderV, s.countV);
    double area = 0.0;
    for (std::size_t a = 0; a + 1 < ku.size(); ++a)
        for (std::size_t b = 0; b + 1 < kv.size(); ++b) {
            const double hu = ku[a + 1] - ku[a], hv = kv[b + 1] - kv[b];
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    const SurfacePoint e = s.evaluate(ku[a] + hu * gx[i], kv[b] + hv * gx[j], 1);
                    area += gw[i] * gw[j] * hu * hv * e.du.cross(e.dv).norm();
                }
        }
    return area;
}

std::vector<std::vector<Eigen::Vector2d>> trimPolygons(const Patch& patch, int samplesPerSpan) {
    // Chordal tolerance in the domain: 2e-4 of its diagonal. A trim circle sampled only
    // per span (a rational circle has three or four) loses about 1 % of the disc's area.
    const auto du = patch.surface.domainU(), dv = patch.surface.domainV();
    const double tol = 2e-4 * std::hypot(du[1] - du[0], dv[1] - dv[0]);
    std::vector<std::vector<Eigen::Vector2d>> polys;
    for (const TrimLoop& loop : patch.trims) {
        std::vector<Eigen::Vector2d> poly;
        for (const NurbsCurve2& c : loop.curves) {
            const auto ks = distinctKnots(c.knots, c.order, c.count());
            const int per = c.order == 2 ? 1 : std::max(samplesPerSpan, 1);
            // Each piece [t0, t1] is split until its midpoint lies within tol of the chord.
            auto refine = [&](auto&& self, double t0, const Eigen::Vector2d& p0, double t1, const Eigen::Vector2d& p1,
                              int depth) -> void {
                const double tm = 0.5 * (t0 + t1);
                const Eigen::Vector2d pm = c.evaluatePoint(tm);
                const Eigen::Vector2d chord = p1 - p0;
                const double len = chord.norm();
                const double off = len > 0.0 ? std::abs(chord.x() * (pm - p0).y() - chord.y() * (pm - p0).x()) / len
                                             : (pm - p0).norm();
                if (depth < 8 && off > tol) {
                    self(self, t0, p0, tm, pm, depth + 1);
                    self(self, tm, pm, t1, p1, depth + 1);
                } else {
                    poly.push_back(p0);
                }
            };
            for (std::size_t a = 0; a + 1 < ks.size(); ++a)
                for (int i = 0; i < per; ++i) {
                    const double t0 = ks[a] + (ks[a + 1] - ks[a]) * i / per;
                    const double t1 = ks[a] + (ks[a + 1] - ks[a]) * (i + 1) / per;
                    if (c.order == 2) poly.push_back(c.evaluatePoint(t0));
                    else refine(refine, t0, c.evaluatePoint(t0), t1, c.evaluatePoint(t1), 0);
                }
        }
        polys.push_back(std::move(poly));
    }
    return polys;
}

std::array<std::array<double, 2>, 2> keptDomain(const Patch& patch,
                                                 const std::vector<std::vector<Eigen::Vector2d>>& polygons) {
    auto du = patch.surface.domainU(), dv = patch.surface.domainV();
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = -lo;
    for (std::size_t l = 0; l < polygons.size() && l < patch.trims.size(); ++l) {
        if (!patch.trims[l].outer) continue;
        for (const auto& q : polygons[l]) {
            lo = lo.cwiseMin(q);
            hi = hi.cwiseMax(q);
        }
    }
    if (lo.x() < hi.x() && lo.y() < hi.y()) {
        du = {std::max(du[0], lo.x()), std::min(du[1], hi.x())};
        dv = {std::max(dv[0], lo.y()), std::min(dv[1], hi.y())};
    }
    return {du, dv};
}

bool insideTrim(const std::vector<std::vector<Eigen::Vector2d>>& polygons, const Eigen::Vector2d& q) {
    if (polygons.empty()) return true;
    bool inside = false;
    for (const auto& poly : polygons) {
        const std::size_t n = poly.size();
        for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
            const Eigen::Vector2d &a = poly[i], &b = poly[j];
            if ((a.y() > q.y()) != (b.y() > q.y())) {
                const double x = a.x() + (q.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
                if (q.x() < x) inside = !inside;
            }
        }
    }
    return inside;
}

std::vector<char> insideTrimGrid(const std::vector<std::vector<Eigen::Vector2d>>& polygons,
                                 const std::vector<double>& us, const std::vector<double>& vs) {
    std::vector<char> out(us.size() * vs.size(), 1);
    if (polygons.empty()) return out;
    std::vector<double> xs;
    for (std::size_t j = 0; j < vs.size(); ++j) {
        // The crossings insideTrim counts, with its own formula: a point is inside where an
        // odd number of them lie to its right (q.x < x).
        const double v = vs[j];
        xs.clear();
        for (const auto& poly : polygons) {
            const std::size_t n = poly.size();
            for (std::size_t i = 0, k = n - 1; i < n; k = i++) {
                const Eigen::Vector2d &a = poly[i], &b = poly[k];
                if ((a.y() > v) != (b.y() > v)) xs.push_back(a.x() + (v - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
            }
        }
        std::sort(xs.begin(), xs.end());
        for (std::size_t i = 0; i < us.size(); ++i) {
            const auto right = xs.end() - std::upper_bound(xs.begin(), xs.end(), us[i]);
            out[j * us.size() + i] = (right & 1) != 0;
        }
    }
    return out;
}

double controlDiagonal(const NurbsSurface& s) {
    if (s.points.empty()) return 0.0;
    Eigen::Vector3d lo = s.points[0], hi = s.points[0];
    for (const auto& p : s.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    return (hi - lo).norm();
}

std::vector<Problem> validatePatch(const Patch& patch, int index, const ValidateOptions& opt) {
    std::vector<Problem> problems;
    patch.surface.check("surface", problems);
    const NurbsSurface& s = patch.surface;
    if (problems.empty()) {
        const double diag = controlDiagonal(s);
        const double area = surfaceArea(s);
        if (!(area > opt.zeroAreaRelative * diag * diag) || diag == 0.0) {
            problems.push_back(Problem{-1, {}, "surface",
                                       "a patch of non-zero area (> " + num(opt.zeroAreaRelative) +
                                           " x bbox diagonal^2)",
                                       "area " + num(area) + " with control-point bbox diagonal " + num(diag)});
        } else {
            // Collapsed to a line: every control point within collinearRelative × the
            // diagonal of one line (float32 input from Blender keeps such a patch's area
            // above any zero test; it flattens to flipped cells). Regression: a spline of
            // 16 collinear points passed, and its atlas had 51 flipped triangles.
            Eigen::Vector3d mean = Eigen::Vector3d::Zero();
            for (const auto& x : s.points) mean += x;
            mean /= static_cast<double>(s.points.size());
            Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
            for (const auto& x : s.points) cov += (x - mean) * (x - mean).transpose();
            const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
            const Eigen::Vector3d axis = eig.eigenvectors().col(2);
            double off = 0.0;
            for (const auto& x : s.points) off = std::max(off, ((x - mean) - (x - mean).dot(axis) * axis).norm());
            if (off <= opt.collinearRelative * diag)
                problems.push_back(Problem{-1, {}, "surface.points",
                                           "control points spanning a surface (off one line by > " +
                                               num(opt.collinearRelative) + " x bbox diagonal)",
                                           "all within " + num(off) + " of one line: the patch is collapsed to a curve"});
        }
    }
    const bool surfaceOk = problems.empty();
    for (std::size_t l = 0; l < patch.trims.size(); ++l) {
        const TrimLoop& loop = patch.trims[l];
        const std::string lf = "trims[" + std::to_string(l) + "]";
        if (loop.curves.empty()) {
            problems.push_back(Problem{-1, {}, lf + ".curves", "at least one curve", "none"});
            continue;
        }
        const std::size_t before = problems.size();
        for (std::size_t c = 0; c < loop.curves.size(); ++c)
            loop.curves[c].check(lf + ".curves[" + std::to_string(c) + "]", problems);
        if (problems.size() != before || !surfaceOk) continue;
        const auto du = s.domainU(), dv = s.domainV();
        const double ddiag = std::hypot(du[1] - du[0], dv[1] - dv[0]);
        const double gapTol = opt.trimGapRelative * ddiag, outTol = opt.trimOutsideRelative * ddiag;
        for (std::size_t c = 0; c < loop.curves.size(); ++c) {
            const NurbsCurve2& cur = loop.curves[c];
            const NurbsCurve2& next = loop.curves[(c + 1) % loop.curves.size()];
            const Eigen::Vector2d end = cur.evaluatePoint(cur.domain()[1]);
            const Eigen::Vector2d start = next.evaluatePoint(next.domain()[0]);
            if ((end - start).norm() > gapTol) {
                const std::size_t cn = (c + 1) % loop.curves.size();
                problems.push_back(Problem{
                    -1, {}, lf + ".curves[" + std::to_string(c) + "]",
                    "a closed loop: its end meets the start of curves[" + std::to_string(cn) + "] " + pt(start) +
                        " within " + num(gapTol),
                    "end " + pt(end) + ", gap " + num((end - start).norm())});
            }
            const auto dom = cur.domain();
            const int samples = 8 * std::max(1, cur.count());
            for (int i = 0; i <= samples; ++i) {
                const Eigen::Vector2d q = cur.evaluatePoint(dom[0] + (dom[1] - dom[0]) * i / samples);
                if (q.x() < du[0] - outTol || q.x() > du[1] + outTol || q.y() < dv[0] - outTol ||
                    q.y() > dv[1] + outTol) {
                    problems.push_back(Problem{
                        -1, {}, lf + ".curves[" + std::to_string(c) + "]",
                        "a curve inside the domain [" + num(du[0]) + ", " + num(du[1]) + "] x [" +
                            num(dv[0]) + ", " + num(dv[1]) + "]",
                        "point " + pt(q)});
                    break;
                }
            }
        }
    }
    if (problems.empty() && !patch.trims.empty()) {
        const double ddiag = std::hypot(s.domainU()[1] - s.domainU()[0], s.domainV()[1] - s.domainV()[0]);
        if (auto crossing = trimCrossing(patch, opt.trimTwistRelative * ddiag)) problems.push_back(*crossing);
    }
    for (Problem& p : problems) {
        p.patch = index;
        p.patchName = patch.name;
    }
    return problems;
}

std::vector<Problem> validate(const Model& model, const ValidateOptions& options) {
    std::vector<Problem> all;
    if (!(model.metresPerUnit > 0.0) || !std::isfinite(model.metresPerUnit))
        all.push_back(Problem{-1, {}, "model.metresPerUnit", "a finite scale > 0", num(model.metresPerUnit)});
    for (std::size_t i = 0; i < model.patches.size(); ++i) {
        auto p = validatePatch(model.patches[i], static_cast<int>(i), options);
        all.insert(all.end(), p.begin(), p.end());
    }
    const int n = static_cast<int>(model.patches.size());
    for (std::size_t k = 0; k < model.adjacency.size(); ++k) {
        const auto [a, b] = model.adjacency[k];
        if (a < 0 || b < 0 || a >= n || b >= n)
            all.push_back(Problem{-1, {}, "model.adjacency[" + std::to_string(k) + "]",
                                  "two patch indices in [0, " + std::to_string(n) + ")",
                                  "(" + std::to_string(a) + ", " + std::to_string(b) + ")"});
    }
    return all;
}

bool Model::adjacent(int a, int b) const {
    if (!topologyKnown || (patches[a].freeEdges && patches[b].freeEdges)) return true;
    return std::binary_search(adjacency.begin(), adjacency.end(), std::make_pair(std::min(a, b), std::max(a, b)));
}

void Model::addAdjacency(int a, int b, double tolerance) {
    topologyKnown = true;
    adjacencyTolerance.resize(adjacency.size(), 0.0);
    const std::pair<int, int> e(std::min(a, b), std::max(a, b));
    auto it = std::lower_bound(adjacency.begin(), adjacency.end(), e);
    const auto k = it - adjacency.begin();
    if (it == adjacency.end() || *it != e) {
        adjacency.insert(it, e);
        adjacencyTolerance.insert(adjacencyTolerance.begin() + k, tolerance);
    } else {
        adjacencyTolerance[k] = std::max(adjacencyTolerance[k], tolerance);
    }
}

double Model::adjacencyToleranceOf(int a, int b) const {
    const std::pair<int, int> e(std::min(a, b), std::max(a, b));
    auto it = std::lower_bound(adjacency.begin(), adjacency.end(), e);
    if (it == adjacency.end() || *it != e) return 0.0;
    const auto k = static_cast<std::size_t>(it - adjacency.begin());
    return k < adjacencyTolerance.size() ? adjacencyTolerance[k] : 0.0;
}

void validateOrThrow(const Model& model, const ValidateOptions& options) {
    auto problems = validate(model, options);
    if (!problems.empty()) throw InvalidInput(std::move(problems));
}

std::pair<NurbsSurface, NurbsSurface> splitSurface(const NurbsSurface& in, bool alongU, double t) {
    NurbsSurface s = in;
    const int order = alongU ? s.orderU : s.orderV;
    const int p = order - 1;
    {
        const std::vector<double>& K = alongU ? s.knotsU : s.knotsV;
        const int have = static_cast<int>(std::count(K.begin(), K.end(), t));
        for (int k = have; k < p; ++k) insertKnot(s, alongU, t);
    }
    const std::vector<double>& K = alongU ? s.knotsU : s.knotsV;
    const int first = static_cast<int>(std::find(K.begin(), K.end(), t) - K.begin());  // first knot equal to t
    const int count = alongU ? s.countU : s.countV, other = alongU ? s.countV : s.countU;
    // Control point first-1 is the point at t; the left piece ends there, the right starts there.
    const int leftCount = first, rightCount = count - first + 1;
    auto piece = [&](int from, int n, std::vector<double> knots) {
        NurbsSurface r;
        r.orderU = s.orderU;
        r.orderV = s.orderV;
        r.countU = alongU ? n : s.countU;
        r.countV = alongU ? s.countV : n;
        (alongU ? r.knotsU : r.knotsV) = std::move(knots);
        (alongU ? r.knotsV : r.knotsU) = alongU ? s.knotsV : s.knotsU;
        for (int j = 0; j < r.countV; ++j)
            for (int i = 0; i < r.countU; ++i) {
                const int si = alongU ? i + from : i, sj = alongU ? j : j + from;
                r.points.push_back(s.point(si, sj));
                if (!s.weights.empty()) r.weights.push_back(s.weight(si, sj));
            }
        (void)other;
        return r;
    };
    std::vector<double> leftKnots(K.begin(), K.begin() + first + p);
    leftKnots.push_back(t);
    std::vector<double> rightKnots = {t};
    rightKnots.insert(rightKnots.end(), K.begin() + first, K.end());
    return {piece(0, leftCount, leftKnots), piece(first - 1, rightCount, rightKnots)};
}

bool closedOver(const PointFunction& s, bool alongU, const ParameterBox& box, double tolerance) {
    const double a0 = alongU ? box.u0 : box.v0, a1 = alongU ? box.u1 : box.v1;
    const double b0 = alongU ? box.v0 : box.u0, b1 = alongU ? box.v1 : box.u1;
    auto at = [&](double a, double b) { return alongU ? s(a, b) : s(b, a); };
    const int samples = 9;
    bool degenerate = true;  // a collapsed edge is not a closed direction
    for (int k = 0; k < samples; ++k) {
        const double w = b0 + (b1 - b0) * k / (samples - 1);
        const Eigen::Vector3d p = at(a0, w), q = at(a1, w);
        if ((p - q).norm() > tolerance) return false;
        if ((at(0.5 * (a0 + a1), w) - p).norm() > tolerance) degenerate = false;
    }
    return !degenerate;
}

bool closedDirection(const NurbsSurface& s, bool alongU, double tolerance) {
    const auto du = s.domainU(), dv = s.domainV();
    return closedOver([&](double u, double v) { return s.evaluatePoint(u, v); }, alongU, {du[0], du[1], dv[0], dv[1]},
                      tolerance * std::max(controlDiagonal(s), 1e-300));
}

std::vector<double> turnSplits(const PointFunction& s, bool alongU, const ParameterBox& box, int piecesPerTurn,
                               const std::vector<double>& knots) {
    const double a0 = alongU ? box.u0 : box.v0, a1 = alongU ? box.u1 : box.v1;
    const double b0 = alongU ? box.v0 : box.u0, b1 = alongU ? box.v1 : box.u1;
    auto at = [&](double a, double b) { return alongU ? s(a, b) : s(b, a); };
    // The turn between the tangents at 257 samples (central differences, one-sided at
    // the ends), summed: exact for a smooth curve to the angle between neighbouring
    // samples' tangents. Tangents of no length (a pole, against the longest isocurve)
    // turn nothing.
    const int n = 256, isocurves = 9;
    const double h = (a1 - a0) / n, e = 0.25 * h;
    std::vector<std::vector<Eigen::Vector3d>> tangent(isocurves, std::vector<Eigen::Vector3d>(n + 1));
    double longest = 0.0;
    for (int j = 0; j < isocurves; ++j) {
        const double b = b0 + (b1 - b0) * j / (isocurves - 1);
        double length = 0.0;
        for (int i = 0; i <= n; ++i) {
            const double t = a0 + h * i;
            // At the ends, one-sided and short, so that the tangent is the end's own.
            const double lo = i == 0 ? a0 : i == n ? a1 - 1e-3 * h : t - e;
            const double hi = i == 0 ? a0 + 1e-3 * h : i == n ? a1 : t + e;
            tangent[j][i] = (at(hi, b) - at(lo, b)) / (hi - lo);
            length += tangent[j][i].norm() * h;
        }
        longest = std::max(longest, length);
    }
    const double tiny = 1e-9 * longest / (a1 - a0);
    // turn[i]: how far the isocurves have turned by sample i, the most over the isocurves.
    std::vector<double> turn(n + 1, 0.0);
    for (int j = 0; j < isocurves; ++j) {
        double sum = 0.0;
        Eigen::Vector3d last = Eigen::Vector3d::Zero();
        for (int i = 0; i <= n; ++i) {
            const Eigen::Vector3d& c = tangent[j][i];
            if (c.norm() > tiny) {
                if (last.norm() > 0.0) sum += std::atan2(last.cross(c).norm(), last.dot(c));
                last = c;
            }
            turn[i] = std::max(turn[i], sum);
        }
    }
    for (int i = 1; i <= n; ++i) turn[i] = std::max(turn[i], turn[i - 1]);
    const double piece = 2.0 * M_PI / std::max(piecesPerTurn, 1);
    // A hair (1 %) over a piece's turn is still one piece: a quarter circle's own pieces
    // are not cut again for the error of the sum.
    const int pieces = std::max(1, static_cast<int>(std::ceil(turn[n] / piece - 1e-2)));
    std::vector<double> cuts;
    for (int k = 1, i = 0; k < pieces; ++k) {
        const double target = turn[n] * k / pieces;
        while (i < n && turn[i + 1] < target) ++i;
        const double span = turn[i + 1] - turn[i];
        const double f = span > 0.0 ? (target - turn[i]) / span : 0.0;
        double t = a0 + h * (i + f);
        // On a knot within half a sample of it: a circle's rational spans end at its
        // quarter turns, and a cut there inserts nothing.
        double nearest = t, gap = 0.5 * h;
        for (double kn : knots)
            if (kn > a0 && kn < a1 && std::abs(kn - t) < gap) {
                gap = std::abs(kn - t);
                nearest = kn;
            }
        cuts.push_back(nearest);
    }
    return cuts;
}

Model splitClosedPatches(const Model& model, int piecesPerTurn, std::vector<int>* origin) {
    Model out;
    out.metresPerUnit = model.metresPerUnit;
    std::vector<std::vector<int>> piecesOf(model.patches.size());  // new indices of each old patch
    if (origin) origin->clear();
    for (std::size_t i = 0; i < model.patches.size(); ++i) {
        const Patch& p = model.patches[i];
        std::vector<NurbsSurface> parts = {p.surface};
        if (!p.isTrimmed() && (closedDirection(p.surface, true) || closedDirection(p.surface, false))) {
            const auto du = p.surface.domainU(), dv = p.surface.domainV();
            const PointFunction at = [&](double u, double v) { return p.surface.evaluatePoint(u, v); };
            for (bool alongU : {true, false}) {
                const std::vector<double> cuts = turnSplits(at, alongU, {du[0], du[1], dv[0], dv[1]}, piecesPerTurn,
                                                            alongU ? p.surface.knotsU : p.surface.knotsV);
                std::vector<NurbsSurface> next;
                for (NurbsSurface rest : parts) {
                    for (double t : cuts) {
                        auto halves = splitSurface(rest, alongU, t);
                        next.push_back(std::move(halves.first));
                        rest = std::move(halves.second);
                    }
                    next.push_back(std::move(rest));
                }
                parts = std::move(next);
            }
        }
        for (std::size_t k = 0; k < parts.size(); ++k) {
            Patch q = p;
            q.surface = std::move(parts[k]);
            if (parts.size() > 1) q.name = p.name + " [" + std::to_string(k + 1) + "/" + std::to_string(parts.size()) + "]";
            piecesOf[i].push_back(static_cast<int>(out.patches.size()));
            out.patches.push_back(std::move(q));
            if (origin) origin->push_back(static_cast<int>(i));
        }
    }
    // Topology: a piece touches what its patch touched (the split itself tells not
    // which piece touches which neighbour: distance decides among them), and its siblings.
    if (model.topologyKnown) {
        out.topologyKnown = true;
        for (std::size_t k = 0; k < model.adjacency.size(); ++k) {
            const auto [a, b] = model.adjacency[k];
            for (int pa : piecesOf[a])
                for (int pb : piecesOf[b]) out.addAdjacency(pa, pb, model.adjacencyToleranceOf(a, b));
        }
        for (const auto& pieces : piecesOf)
            for (int pa : pieces)
                for (int pb : pieces)
                    if (pa < pb) out.addAdjacency(pa, pb);
    }
    return out;
}

}  // namespace nurbs_atlas
