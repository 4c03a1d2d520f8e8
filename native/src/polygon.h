#pragma once
// Internal: exact area computations on closed polygons in the plane (chart
// outlines). A region is a set of loops, outer loops counter-clockwise and holes
// clockwise, so that the signed areas add up to the region's area.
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

/// Area of the intersection of two regions, exactly for polygons: by Green's
/// theorem, the parts of A's boundary inside B plus the parts of B's boundary
/// inside A. Boundary pieces closer than `eps` to the other region's boundary
/// are shared: counted once where both run the same way, not at all where they
/// run opposite ways (two patches touching along a seam, whose polylines follow
/// the same curve with different vertices), so regions that only touch give 0.
/// Either region may be mirrored (all its loops reversed).
double intersectionArea(const Region2& a, const Region2& b, double eps);

}  // namespace nurbs_atlas::detail
