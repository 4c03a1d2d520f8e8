#include "polygon.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <clipper.hpp>

namespace nurbs_atlas::detail {

double signedArea(const Loop2& loop) {
    double a = 0.0;
    const std::size_t n = loop.size();
    for (std::size_t i = 0; i < n; ++i) {
        const auto& p = loop[i];
        const auto& q = loop[(i + 1) % n];
        a += p.x() * q.y() - q.x() * p.y();
    }
    return 0.5 * a;
}

double regionArea(const Region2& region) {
    double a = 0.0;
    for (const auto& l : region) a += signedArea(l);
    return a;
}

Box2 regionBox(const Region2& region) {
    Box2 b;
    for (const auto& l : region)
        for (const auto& p : l) b.add(p);
    return b;
}

namespace {

/// Whether edge a–b crosses the ray from p towards +x (the even-odd test's step).
bool crossesRay(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
    if ((a.y() > p.y()) == (b.y() > p.y())) return false;
    return p.x() < a.x() + (p.y() - a.y()) / (b.y() - a.y()) * (b.x() - a.x());
}

}  // namespace

bool insideRegion(const Region2& region, const Eigen::Vector2d& p) {
    bool in = false;
    for (const auto& l : region) {
        const std::size_t n = l.size();
        for (std::size_t i = 0, j = n - 1; i < n; j = i++)
            if (crossesRay(l[i], l[j], p)) in = !in;
    }
    return in;
}

namespace {

/// Clipper works on integers: coordinates scaled so that the regions' box spans ±kUnits
/// (below Clipper's 2^30, where it needs no 128-bit products), a unit 1e-9 of the box.
constexpr double kUnits = 1e9;

ClipperLib::Paths toPaths(const Region2& r, const Eigen::Vector2d& centre, double scale) {
    ClipperLib::Paths out;
    for (const auto& l : r) {
        ClipperLib::Path p;
        p.reserve(l.size());
        for (const auto& q : l)
            p.emplace_back(static_cast<ClipperLib::cInt>(std::llround((q.x() - centre.x()) * scale)),
                           static_cast<ClipperLib::cInt>(std::llround((q.y() - centre.y()) * scale)));
        out.push_back(std::move(p));
    }
    return out;
}

/// The part of region r inside box `keep`, loop by loop (Sutherland-Hodgman against each of
/// the box's sides: a convex window keeps every point's even-odd count inside it; the
/// pieces a loop leaves along the box's sides have no area). A loop inside the box is kept
/// as it is, one outside it dropped.
Region2 clippedTo(const Region2& r, const Box2& keep) {
    Region2 out;
    for (const auto& loop : r) {
        Box2 b;
        for (const auto& p : loop) b.add(p);
        if (!b.overlaps(keep)) continue;
        if (b.lo.x() >= keep.lo.x() && b.lo.y() >= keep.lo.y() && b.hi.x() <= keep.hi.x() && b.hi.y() <= keep.hi.y()) {
            out.push_back(loop);
            continue;
        }
        Loop2 cur = loop, next;
        for (int side = 0; side < 4 && !cur.empty(); ++side) {
            const int axis = side / 2;
            const bool below = side % 2 == 0;  // keep coordinate >= lo, or <= hi
            const double at = below ? keep.lo[axis] : keep.hi[axis];
            auto inside = [&](const Eigen::Vector2d& p) { return below ? p[axis] >= at : p[axis] <= at; };
            next.clear();
            for (std::size_t i = 0, j = cur.size() - 1; i < cur.size(); j = i++) {
                const Eigen::Vector2d &a = cur[j], &b = cur[i];
                const bool ia = inside(a), ib = inside(b);
                if (ia != ib) {
                    const double s = (at - a[axis]) / (b[axis] - a[axis]);
                    Eigen::Vector2d x = a + s * (b - a);
                    x[axis] = at;
                    next.push_back(x);
                }
                if (ib) next.push_back(b);
            }
            std::swap(cur, next);
        }
        if (cur.size() >= 3) out.push_back(std::move(cur));
    }
    return out;
}

double pathsArea(const ClipperLib::Paths& paths) {
    double a = 0.0;
    for (const auto& p : paths) a += ClipperLib::Area(p);
    return a;
}

}  // namespace

// The intersection exactly (Clipper, even-odd like insideRegion), then eroded by eps/2:
// erosion distributes over intersection (a disc lies in A ∩ B iff it lies in both), so this
// is the overlap of the two regions each shrunk by eps/2, where every sliver narrower than
// eps between two outlines that follow one seam through different vertices vanishes, and
// a real overlap loses only a strip eps/2 wide along its border. Clipping, not a sum of
// boundary pieces judged by their distance to the other outline: where two outlines share a
// stretch and then part, such a piece lies near both and can fall on the wrong side.
double intersectionArea(const Region2& a, const Region2& b, double eps, double limit) {
    Box2 ba = regionBox(a), bb = regionBox(b);
    if (ba.empty() || bb.empty()) return 0.0;
    // An outline that is not a number somewhere overlaps for all one can tell.
    auto finite = [](const Region2& r) {
        return std::all_of(r.begin(), r.end(), [](const Loop2& l) {
            return std::all_of(l.begin(), l.end(), [](const Eigen::Vector2d& p) { return p.allFinite(); });
        });
    };
    if (!finite(a) || !finite(b)) return std::numeric_limits<double>::infinity();
    if (!ba.overlaps(bb)) return 0.0;
    Box2 both = ba;
    both.add(bb.lo);
    both.add(bb.hi);
    const Eigen::Vector2d centre = 0.5 * (both.lo + both.hi);
    const double half = std::max(0.5 * (both.hi - both.lo).maxCoeff(), 1e-300);
    const double scale = kUnits / half;
    // Only the parts of each inside the other's box can meet.
    Box2 meet;
    meet.lo = ba.lo.cwiseMax(bb.lo);
    meet.hi = ba.hi.cwiseMin(bb.hi);
    ClipperLib::Clipper clip;
    clip.AddPaths(toPaths(clippedTo(a, meet), centre, scale), ClipperLib::ptSubject, true);
    clip.AddPaths(toPaths(clippedTo(b, meet), centre, scale), ClipperLib::ptClip, true);
    ClipperLib::Paths common;
    clip.Execute(ClipperLib::ctIntersection, common, ClipperLib::pftEvenOdd, ClipperLib::pftEvenOdd);
    if (common.empty()) return 0.0;
    const double before = std::max(0.0, pathsArea(common)) / (scale * scale);
    if (before <= limit) return before;
    const double r = 0.5 * eps * scale;
    if (r >= 1.0) {
        ClipperLib::ClipperOffset erode(2.0);
        erode.AddPaths(common, ClipperLib::jtMiter, ClipperLib::etClosedPolygon);
        ClipperLib::Paths kept;
        erode.Execute(kept, -r);
        common = std::move(kept);
    }
    return std::max(0.0, pathsArea(common)) / (scale * scale);
}

}  // namespace nurbs_atlas::detail
