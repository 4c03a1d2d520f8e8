#pragma once
// Internal: area computations on closed polygons in the plane (chart
// outlines). A region is a set of loops, outer loops counter-clockwise and holes
// clockwise, so that the signed areas add up to the region's area.
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace nurbs_atlas::detail {

using Loop2 = std::vector<Eigen::Vector2d>;  // closed: no repeated end point
using Region2 = std::vector<Loop2>;

double signedArea(const Loop2& loop);
double regionArea(const Region2& region);

struct Box2 {
    Eigen::Vector2d lo{1e300, 1e300}, hi{-1e300, -1e300};
    void add(const Eigen::Vector2d& p) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    bool overlaps(const Box2& o) const {
        return lo.x() <= o.hi.x() && o.lo.x() <= hi.x() && lo.y() <= o.hi.y() && o.lo.y() <= hi.y();
    }
    bool empty() const { return lo.x() > hi.x(); }
};
Box2 regionBox(const Region2& region);

/// Even-odd point in region.
bool insideRegion(const Region2& region, const Eigen::Vector2d& p);

/// Area of the intersection of two regions (even-odd, either may be mirrored), each
/// shrunk by eps/2: slivers narrower than `eps` between outlines that follow one seam
/// through different vertices count nothing, so regions that only touch give 0 and a
/// region with itself gives its area less a strip eps/2 wide along its border. Exact for
/// polygons to 1e-9 of the regions' box (Clipper's integer grid); infinite where a
/// coordinate is not finite. With `limit`, an intersection of at most `limit` before it is
/// shrunk is returned as it is (the shrunk one is no larger): the answer is exact where it
/// exceeds `limit`, at most `limit` where the exact one is.
double intersectionArea(const Region2& a, const Region2& b, double eps,
                        double limit = -std::numeric_limits<double>::infinity());

}  // namespace nurbs_atlas::detail
