// The sewing pattern's pieces: each chart's patches joined into one outline, the seam
// allowance, labels, notches and grain, and the nesting on a roll.
//
// Polygon union and offsetting go through Clipper (Debian's libpolyclipping): the union
// of a chart's patches must close the hair-thin slivers left where two sewn patches'
// boundary polylines follow the same curve through different vertices, and an offset
// with mitred corners is what a seam allowance is.
#include "nurbs_atlas/pattern.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <tuple>

#include <clipper.hpp>

#include "nurbs_atlas/errors.h"
#include "nurbs_atlas/run_context.h"
#include "polygon.h"

namespace nurbs_atlas {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kClipperUnitsPerMm = 1000.0;  // Clipper works on integers: 1 µm

using Loops = std::vector<std::vector<Eigen::Vector2d>>;

ClipperLib::Paths toPaths(const Loops& loops) {
    ClipperLib::Paths out;
    for (const auto& l : loops) {
        ClipperLib::Path p;
        p.reserve(l.size());
        for (const auto& q : l)
            p.emplace_back(static_cast<ClipperLib::cInt>(std::llround(q.x() * kClipperUnitsPerMm)),
                           static_cast<ClipperLib::cInt>(std::llround(q.y() * kClipperUnitsPerMm)));
        out.push_back(std::move(p));
    }
    return out;
}

Loops toLoops(const ClipperLib::Paths& paths) {
    Loops out;
    for (const auto& p : paths) {
        std::vector<Eigen::Vector2d> l;
        l.reserve(p.size());
        for (const auto& q : p) l.emplace_back(q.X / kClipperUnitsPerMm, q.Y / kClipperUnitsPerMm);
        out.push_back(std::move(l));
    }
    return out;
}

/// `paths` grown (delta > 0) or shrunk by delta mm, mitred corners (squared beyond twice delta).
ClipperLib::Paths offset(const ClipperLib::Paths& paths, double deltaMm) {
    ClipperLib::ClipperOffset co(2.0);
    co.AddPaths(paths, ClipperLib::jtMiter, ClipperLib::etClosedPolygon);
    ClipperLib::Paths out;
    co.Execute(out, deltaMm * kClipperUnitsPerMm);
    return out;
}

double perimeter(const std::vector<Eigen::Vector2d>& l) {
    double s = 0.0;
    for (std::size_t i = 0; i < l.size(); ++i) s += (l[(i + 1) % l.size()] - l[i]).norm();
    return s;
}

Eigen::Vector2d rotated(const Eigen::Vector2d& p, double a) {
    const double c = std::cos(a), s = std::sin(a);
    return {c * p.x() - s * p.y(), s * p.x() + c * p.y()};
}

double distanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d d = b - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    return (a + t * d - p).norm();
}

double distanceToBoundary(const Loops& region, const Eigen::Vector2d& p) {
    double best = 1e300;
    for (const auto& l : region)
        for (std::size_t i = 0; i < l.size(); ++i) best = std::min(best, distanceToSegment(p, l[i], l[(i + 1) % l.size()]));
    return best;
}

/// A point deep inside the region (where a name fits), and its distance to the boundary:
/// of a grid of candidates inside, the farthest from the boundary, refined once around it.
std::pair<Eigen::Vector2d, double> deepPoint(const Loops& region) {
    const detail::Box2 b = detail::regionBox(region);
    Eigen::Vector2d best = 0.5 * (b.lo + b.hi);
    double room = -1.0;
    Eigen::Vector2d lo = b.lo, hi = b.hi;
    for (int pass = 0; pass < 2; ++pass) {
        constexpr int N = 16;
        const Eigen::Vector2d step = (hi - lo) / N;
        for (int j = 0; j < N; ++j)
            for (int i = 0; i < N; ++i) {
                const Eigen::Vector2d p = lo + Eigen::Vector2d((i + 0.5) * step.x(), (j + 0.5) * step.y());
                if (!detail::insideRegion(region, p)) continue;
                const double d = distanceToBoundary(region, p);
                if (d > room) {
                    room = d;
                    best = p;
                }
            }
        lo = best - step;
        hi = best + step;
    }
    return {best, std::max(room, 0.0)};
}

/// Label of the k-th cut seam: A..Z, AA..ZZ, ...
std::string seamLabel(int k) {
    std::string s;
    ++k;
    while (k > 0) {
        const int r = (k - 1) % 26;
        s.insert(s.begin(), static_cast<char>('A' + r));
        k = (k - 1) / 26;
    }
    return s;
}

/// The turns (radians, counter-clockwise) a piece may take on the roll, whose grain
/// points at `grainAngle` in the atlas: the grain along the roll's length (+y) or against
/// it, give or take alpha (strictness weak), or any turn (none).
std::vector<double> allowedTurns(Strictness s, double grainAngle, double alpha) {
    const double along = 0.5 * kPi - grainAngle;
    std::vector<double> turns;
    if (s == Strictness::None || alpha >= kPi) {
        for (int k = 0; k < 24; ++k) turns.push_back(along + k * kPi / 12);
        return turns;
    }
    std::vector<double> offsets = {0.0};
    if (s == Strictness::Weak && alpha > 1e-6) offsets = {0.0, -0.5 * alpha, 0.5 * alpha, -alpha, alpha};
    for (double flip : {0.0, kPi})
        for (double o : offsets) turns.push_back(along + flip + o);
    return turns;
}

/// The turn that makes the piece narrowest across the roll (x): one edge of its convex hull
/// along the roll's length, the one the hull is thinnest across.
double narrowestTurn(const Loops& region) {
    std::vector<Eigen::Vector2d> pts;
    for (const auto& l : region) pts.insert(pts.end(), l.begin(), l.end());
    std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
        return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y();
    });
    if (pts.size() < 3) return 0.0;
    auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
        return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
    };
    std::vector<Eigen::Vector2d> hull(2 * pts.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {  // Andrew's monotone chain
        while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
        hull[k++] = pts[i];
    }
    for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
        while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
        hull[k++] = pts[i];
    }
    hull.resize(k - 1);
    double best = 1e300, turn = 0.0;
    for (std::size_t i = 0; i < hull.size(); ++i) {
        const Eigen::Vector2d e = (hull[(i + 1) % hull.size()] - hull[i]);
        if (e.norm() == 0.0) continue;
        const Eigen::Vector2d nrm = Eigen::Vector2d(-e.y(), e.x()).normalized();
        double lo = 1e300, hi = -1e300;
        for (const auto& q : hull) {
            lo = std::min(lo, q.dot(nrm));
            hi = std::max(hi, q.dot(nrm));
        }
        if (hi - lo < best) {
            best = hi - lo;
            turn = 0.5 * kPi - std::atan2(e.y(), e.x());
        }
    }
    return turn;
}

/// An angle folded into (-π, π].
double folded(double a) {
    a = std::fmod(a, 2 * kPi);
    if (a <= -kPi) a += 2 * kPi;
    if (a > kPi) a -= 2 * kPi;
    return a;
}

/// What every step of buildPattern reads: the atlas' parts and the scale to millimetres.
struct PatternInputs {
    const Model& model;
    const SeamGraph& g;
    const std::vector<SeamState>& states;
    const std::vector<TextureSurface>& textures;
    const std::vector<int>& patchChart;
    double mm = 1.0;  ///< atlas units → mm: atlas / scale = model units, × metres per unit × 1000
    int n = 0;        ///< patches
    int nc = 0;       ///< charts (pieces)

    /// Patch p's point at (u,v) in the atlas, in mm.
    Eigen::Vector2d at(int p, const Eigen::Vector2d& uv) const {
        return textures[p].evaluatePoint(uv.x(), uv.y()) * mm;
    }
};

/// Each patch's outline in the atlas (mm), every patch counter-clockwise (a patch mirrored
/// relative to (u,v) has its loops reversed), and its area.
void patchOutlines(const PatternInputs& in, std::vector<Loops>& outline, std::vector<double>& outlineArea) {
    outline.assign(in.n, {});
    outlineArea.assign(in.n, 0.0);
    for (int p = 0; p < in.n; ++p) {
        double signedSum = 0.0;
        for (const auto& loop : in.g.boundaries[p].loops) {
            std::vector<Eigen::Vector2d> l;
            l.reserve(loop.vertices.size());
            for (const auto& v : loop.vertices) l.push_back(in.at(p, v.uv));
            signedSum += detail::signedArea(l);
            outline[p].push_back(std::move(l));
        }
        if (signedSum < 0.0)
            for (auto& l : outline[p]) std::reverse(l.begin(), l.end());
        outlineArea[p] = std::abs(signedSum);
    }
}

/// Per patch, loop and boundary vertex: whether it is sewn (marked on the seam's first patch
/// only: one side draws the border). Returns the widest sewn gap of each chart (mm).
std::vector<double> markSewn(const PatternInputs& in, std::vector<std::vector<std::vector<char>>>& sewn) {
    const SeamGraph& g = in.g;
    sewn.assign(in.n, {});
    for (int p = 0; p < in.n; ++p) {
        sewn[p].resize(g.boundaries[p].loops.size());
        for (std::size_t L = 0; L < g.boundaries[p].loops.size(); ++L)
            sewn[p][L].assign(g.boundaries[p].loops[L].vertices.size(), 0);
    }
    std::vector<double> widestGap(in.nc, 0.0);
    for (std::size_t k = 0; k < g.seams.size(); ++k) {
        if (in.states[k] != SeamState::Sewn) continue;
        for (int id : g.seams[k].springs) {
            const Spring& sp = g.springs[id];
            if (sp.a == g.seams[k].a) sewn[sp.a][sp.loopA][sp.vertexA] = 1;
            if (in.patchChart[sp.a] == in.patchChart[sp.b])
                widestGap[in.patchChart[sp.a]] =
                    std::max(widestGap[in.patchChart[sp.a]], (in.at(sp.a, sp.uvA) - in.at(sp.b, sp.uvB)).norm());
        }
    }
    return widestGap;
}

/// A piece's outline: the union of its patches' outlines, closed over its sewn gaps (the
/// widest `gap`), its sewing and cut lines, areas and label point.
void outlinePiece(PatternPiece& piece, const std::vector<Loops>& outline, const std::vector<double>& outlineArea,
                  double gap, const PatternOptions& opt) {
    ClipperLib::Paths all;
    for (int p : piece.patches) {
        const ClipperLib::Paths q = toPaths(outline[p]);
        all.insert(all.end(), q.begin(), q.end());
        piece.patchArea += outlineArea[p];
    }
    // Closing (grow, then shrink by as much) bridges the sewn gaps; what remains of the
    // slivers between two sides of a sewn border is a hole thinner than a cut can be.
    const double delta = std::max(0.005, 2.0 * gap);
    const ClipperLib::Paths closed = offset(offset(all, delta), -delta);
    Loops loops = toLoops(closed);
    double size = 0.0;
    {
        const detail::Box2 b = detail::regionBox(loops);
        if (!b.empty()) size = (b.hi - b.lo).norm();
    }
    const double thinnest = std::max(4.0 * delta, 1e-3 * size);
    double outer = 0.0;
    for (const auto& l : loops) outer += std::max(0.0, detail::signedArea(l));
    Loops kept;
    for (auto& l : loops) {
        const double a = detail::signedArea(l);
        const bool sliver = a < 0.0 && 2.0 * std::abs(a) / std::max(perimeter(l), 1e-300) < thinnest;
        const bool crumb = std::abs(a) < 1e-6 * outer;
        if (!sliver && !crumb) kept.push_back(std::move(l));
    }
    piece.sewLine = std::move(kept);
    piece.area = detail::regionArea(piece.sewLine);
    piece.cutLine = opt.seamAllowanceMm > 0.0 ? toLoops(offset(toPaths(piece.sewLine), opt.seamAllowanceMm))
                                              : piece.sewLine;
    piece.cutArea = detail::regionArea(piece.cutLine);
    std::tie(piece.labelAt, piece.labelRoom) = deepPoint(piece.sewLine);
}

/// Patch borders inside a piece: runs of sewn segments (of one side: the other runs along
/// the same line).
void traceSewnBorders(const PatternInputs& in, const std::vector<std::vector<std::vector<char>>>& sewn, Pattern& out) {
    for (int p = 0; p < in.n; ++p)
        for (std::size_t L = 0; L < in.g.boundaries[p].loops.size(); ++L) {
            const auto& loop = in.g.boundaries[p].loops[L];
            const int m = static_cast<int>(loop.vertices.size());
            // Start the walk at a vertex that is not sewn, so runs do not wrap around.
            int start = 0;
            while (start < m && sewn[p][L][start]) ++start;
            PatternPolyline run;
            run.piece = in.patchChart[p];
            auto flush = [&] {
                if (run.points.size() >= 2) out.sewnBorders.push_back(run);
                run.points.clear();
            };
            for (int s = 0; s < m; ++s) {
                const int k = (start + s) % m, k1 = (k + 1) % m;
                if (sewn[p][L][k] && sewn[p][L][k1]) {
                    if (run.points.empty()) run.points.push_back(in.at(p, loop.vertices[k].uv));
                    run.points.push_back(in.at(p, loop.vertices[k1].uv));
                } else {
                    flush();
                }
            }
            flush();
        }
}

/// Cut seams: the same label and the same notches on both sides, labels inside the piece.
void markCutSeams(const PatternInputs& in, const PatternOptions& opt, Pattern& out) {
    const SeamGraph& g = in.g;
    for (std::size_t k = 0; k < g.seams.size(); ++k) {
        const Seam& sm = g.seams[k];
        if (in.states[k] == SeamState::Sewn || sm.springs.size() < 2) continue;
        const std::string name = seamLabel(out.cutSeams++);
        std::vector<int> sideA;
        for (int id : sm.springs)
            if (g.springs[id].a == sm.a) sideA.push_back(id);
        if (sideA.size() < 2) sideA.assign(sm.springs.begin(), sm.springs.end());
        std::sort(sideA.begin(), sideA.end(), [&](int x, int y) {
            const Spring& a = g.springs[x];
            const Spring& b = g.springs[y];
            return a.loopA != b.loopA ? a.loopA < b.loopA : a.vertexA < b.vertexA;
        });
        auto mark = [&](int p, const Eigen::Vector2d& uv, const Eigen::Vector2d& uvNext, bool text) {
            const int piece = in.patchChart[p];
            const Eigen::Vector2d x = in.at(p, uv), y = in.at(p, uvNext);
            Eigen::Vector2d d = y - x;
            if (d.norm() == 0.0) d = Eigen::Vector2d(1, 0);
            Eigen::Vector2d nrm = Eigen::Vector2d(-d.y(), d.x()).normalized();
            if (!detail::insideRegion(out.pieces[piece].sewLine, x + 3.0 * nrm)) nrm = -nrm;
            if (text) {
                out.seamLabels.push_back({piece, name, x + 3.0 * nrm});
            } else {
                out.notches.push_back({piece, x - 0.5 * opt.notchLength * nrm, x + 0.5 * opt.notchLength * nrm});
            }
        };
        const int m = static_cast<int>(sideA.size());
        for (int f : {m / 4, m / 2, (3 * m) / 4}) {
            const int i = std::clamp(f, 0, m - 2);
            const Spring& sp = g.springs[sideA[i]];
            const Spring& next = g.springs[sideA[i + 1]];
            const bool text = f == m / 2;
            // Side A at its own vertex, side B at the same 3D point.
            mark(sp.a, sp.uvA, next.uvA, text);
            mark(sp.b, sp.uvB, next.uvB, text);
        }
    }
}

/// Grain: per piece the angle of the main texture direction in the atlas, area-weighted over
/// the piece's patches (§5.2's d); its spread gives the piece's α.
std::vector<double> pieceGrain(const PatternInputs& in, const std::vector<double>& outlineArea,
                               const PatternOptions& opt, Pattern& out) {
    std::vector<Eigen::Vector2d> grain(in.nc, Eigen::Vector2d::Zero());
    std::vector<double> grainWeight(in.nc, 0.0);
    for (int p = 0; p < in.n; ++p) {
        double alpha = 0.0;
        const Strictness s = opt.strictness == Strictness::Strong ? Strictness::Strong : Strictness::Weak;
        const Eigen::Vector2d d = mainTextureDirection(in.model.patches[p], in.textures[p], opt.direction, s, alpha);
        grain[in.patchChart[p]] += outlineArea[p] * d;
        grainWeight[in.patchChart[p]] += outlineArea[p];
    }
    std::vector<double> grainAngle(in.nc, 0.5 * kPi);
    for (int c = 0; c < in.nc; ++c) {
        PatternPiece& piece = out.pieces[c];
        const double len = grain[c].norm();
        if (len > 1e-9 * std::max(grainWeight[c], 1e-300)) grainAngle[c] = std::atan2(grain[c].y(), grain[c].x());
        const double spread = grainWeight[c] > 0.0 ? 2.0 * std::acos(std::min(1.0, len / grainWeight[c])) : kPi;
        piece.alpha = opt.strictness == Strictness::None ? 1e300 : opt.strictness == Strictness::Strong ? 0.0 : spread;
    }
    return grainAngle;
}

/// Where each piece goes: turned by `turn` about `pivot`, then moved by `shift`.
struct PieceMotions {
    std::vector<double> turn;
    std::vector<Eigen::Vector2d> shift, pivot;
};

/// The pieces nested on the roll (`out.width`, `out.length`), each at a turn the strictness
/// allows; throws InvalidInput naming every piece wider than the roll at all of them.
PieceMotions nestPieces(const std::vector<double>& grainAngle, const PatternOptions& opt, const RunContext* context,
                        Pattern& out) {
    const int nc = static_cast<int>(out.pieces.size());
    PieceMotions mv{std::vector<double>(nc, 0.0), std::vector<Eigen::Vector2d>(nc, Eigen::Vector2d::Zero()),
                    std::vector<Eigen::Vector2d>(nc, Eigen::Vector2d::Zero())};
    std::vector<std::vector<ChartOutline>> candidates(nc);
    std::vector<std::vector<double>> turns(nc);
    for (int c = 0; c < nc; ++c) {
        mv.pivot[c] = out.pieces[c].labelAt;
        turns[c] = allowedTurns(opt.strictness, grainAngle[c], out.pieces[c].alpha);
        if (opt.strictness == Strictness::None || out.pieces[c].alpha >= kPi) {
            const double t = narrowestTurn(out.pieces[c].cutLine);
            turns[c].insert(turns[c].end(), {t, t + kPi});
        }
        for (double t : turns[c]) {
            ChartOutline o;
            o.area = out.pieces[c].cutArea;
            for (const auto& l : out.pieces[c].cutLine) {
                std::vector<Eigen::Vector2d> r;
                r.reserve(l.size());
                for (const auto& q : l) r.push_back(rotated(q - mv.pivot[c], t));
                o.loops.push_back(std::move(r));
            }
            candidates[c].push_back(std::move(o));
        }
    }
    StripOptions so;
    so.width = out.width;
    so.gap = opt.gapMm;
    so.cellsAcross = static_cast<int>(std::clamp(out.width / std::max(0.5 * opt.gapMm, 1e-3), 300.0, 1000.0));
    so.shuffles = nc <= 100 ? 16 : nc <= 200 ? 4 : 0;  // each order costs a pass: many for few pieces
    const StripResult r = packStrip(candidates, so, context);
    if (!r.tooWide.empty()) {
        std::vector<Problem> problems;
        for (std::size_t i = 0; i < r.tooWide.size(); ++i) {
            const int c = r.tooWide[i];
            char expected[160], found[64];
            std::snprintf(expected, sizeof expected, "a roll at least %.1f mm wide (%s across at its narrowest allowed turn)",
                          r.neededWidth[i], out.pieces[c].name.c_str());
            std::snprintf(found, sizeof found, "%.1f mm", out.width);
            problems.push_back(Problem{-1, {}, "roll width", expected, found});
        }
        throw InvalidInput(std::move(problems));
    }
    for (int c = 0; c < nc; ++c) {
        mv.turn[c] = turns[c][r.pieces[c].candidate];
        mv.shift[c] = r.pieces[c].offset;
    }
    out.length = r.length;
    return mv;
}

/// Moves every piece and its marks where it goes (`place`) and draws its grain line: through
/// the name's point, along the grain, over the middle 70 % of the chord of the piece there.
template <class Place>
void placePieces(const Place& place, const std::vector<double>& turn, const std::vector<double>& grainAngle,
                 Pattern& out) {
    for (int c = 0; c < static_cast<int>(out.pieces.size()); ++c) {
        PatternPiece& piece = out.pieces[c];
        for (Loops* loops : {&piece.sewLine, &piece.cutLine})
            for (auto& l : *loops)
                for (auto& q : l) q = place(c, q);
        piece.labelAt = place(c, piece.labelAt);
        piece.rotation = turn[c];
        const Eigen::Vector2d dir = rotated(Eigen::Vector2d(std::cos(grainAngle[c]), std::sin(grainAngle[c])), turn[c]);
        double ahead = 1e300, behind = -1e300;
        for (const auto& l : piece.sewLine)
            for (std::size_t i = 0; i < l.size(); ++i) {
                const Eigen::Vector2d a = l[i] - piece.labelAt, e = l[(i + 1) % l.size()] - l[i];
                const double den = dir.x() * e.y() - dir.y() * e.x();
                if (std::abs(den) < 1e-300) continue;
                const double t = (a.x() * e.y() - a.y() * e.x()) / den;  // along the grain
                const double s = (a.x() * dir.y() - a.y() * dir.x()) / den;  // along the edge
                if (s < 0.0 || s > 1.0) continue;
                if (t > 0.0) ahead = std::min(ahead, t);
                else behind = std::max(behind, t);
            }
        if (ahead > 1e299 || behind < -1e299) {  // no chord (a degenerate piece)
            ahead = piece.labelRoom;
            behind = -piece.labelRoom;
        }
        piece.grainFrom = piece.labelAt + 0.7 * behind * dir;
        piece.grainTo = piece.labelAt + 0.7 * ahead * dir;
        piece.grainTurn = folded(std::atan2(dir.y(), dir.x()) - 0.5 * kPi);
    }
    for (auto& b : out.sewnBorders)
        for (auto& q : b.points) q = place(b.piece, q);
    for (auto& l : out.seamLabels) l.at = place(l.piece, l.at);
    for (auto& m : out.notches) {
        m.a = place(m.piece, m.a);
        m.b = place(m.piece, m.b);
    }
}

}  // namespace

Pattern buildPattern(const Model& model, const SeamGraph& g, const std::vector<SeamState>& states,
                     const std::vector<TextureSurface>& textures, const std::vector<int>& patchChart,
                     double atlasScale, const PatternOptions& opt, const RunContext* context) {
    Pattern out;
    out.seamAllowanceMm = std::max(0.0, opt.seamAllowanceMm);
    PatternInputs in{model, g, states, textures, patchChart};
    in.n = static_cast<int>(model.patches.size());
    for (int c : patchChart) in.nc = std::max(in.nc, c + 1);
    in.mm = 1000.0 * model.metresPerUnit / std::max(atlasScale, 1e-300);
    std::vector<Loops> outline;
    std::vector<double> outlineArea;
    patchOutlines(in, outline, outlineArea);
    std::vector<std::vector<std::vector<char>>> sewn;
    const std::vector<double> widestGap = markSewn(in, sewn);
    // Pieces: the union of each chart's patches.
    out.pieces.resize(in.nc);
    for (int p = 0; p < in.n; ++p) out.pieces[patchChart[p]].patches.push_back(p);
    for (int c = 0; c < in.nc; ++c) {
        if (context) context->throwIfCancelled();
        PatternPiece& piece = out.pieces[c];
        piece.chart = c;
        piece.name = "chart " + std::to_string(c);
        outlinePiece(piece, outline, outlineArea, widestGap[c], opt);
    }
    traceSewnBorders(in, sewn, out);
    markCutSeams(in, opt, out);
    const std::vector<double> grainAngle = pieceGrain(in, outlineArea, opt, out);
    // Layout: nested on the roll, or where the atlas put them.
    const bool nest = opt.rollWidthMm > 0.0 || opt.seamAllowanceMm > 0.0;
    PieceMotions mv{std::vector<double>(in.nc, 0.0), {}, {}};
    if (nest) {
        out.nested = true;
        out.width = opt.rollWidthMm > 0.0 ? opt.rollWidthMm : in.mm;
        mv = nestPieces(grainAngle, opt, context, out);
    } else {
        out.width = out.length = in.mm;
    }
    auto place = [&](int c, const Eigen::Vector2d& p) -> Eigen::Vector2d {
        return nest ? Eigen::Vector2d(rotated(p - mv.pivot[c], mv.turn[c]) + mv.shift[c]) : p;
    };
    placePieces(place, mv.turn, grainAngle, out);
    double cut = 0.0;
    for (const auto& piece : out.pieces) cut += piece.cutArea;
    out.yield = out.width > 0.0 && out.length > 0.0 ? cut / (out.width * out.length) : 0.0;
    return out;
}

Pattern buildPattern(const Model& model, const AtlasResult& atlas, const PatternOptions& options,
                     const RunContext* context) {
    std::vector<TextureSurface> textures;
    std::vector<int> chart;
    for (const auto& p : atlas.patches) {
        textures.push_back(p.texture);
        chart.push_back(p.chart);
    }
    return buildPattern(model, atlas.seams, atlas.seamStates, atlasUnits(textures, atlas.extent()), chart,
                        atlas.atlasScale, options, context);
}

}  // namespace nurbs_atlas
