#pragma once
/// \file pack.h
/// Packing charts into the atlas (paper §6 and beyond): the unit square of (u,v), which a
/// texture of any aspect fills, at square texels (see PackOptions::textureWidth).
///  * `Boxes`: the paper's — the charts' bounding boxes sorted by height on shelves,
///    the shelf width chosen to keep the atlas square and small (Sander et al. 2001).
///  * `Free`: the charts' real outlines on a raster, largest first, each where it ends
///    lowest (then leftmost) anywhere in the free cells — under other charts' overhangs and
///    inside rings too; several atlas widths are tried, and one as wide as the square where
///    a long chart makes the packing taller than wide.
///  * `Horizon` (default): `Free` up to 400 charts, past that Lévy et al. 2002 — each
///    chart drops onto the horizon (the top profile of what is packed); the shelf packing
///    too, and the tighter result is kept.
/// 90° rotations are tried only when allowed (alignment strictness none), so a main
/// texture direction stays up. A margin in pixels of the target texture keeps filtering
/// from bleeding between charts: each chart is tested with it against the others as placed.
#include <vector>

#include <Eigen/Core>

#include "nurbs_atlas/nurbs.h"

namespace nurbs_atlas {

class RunContext;
struct PatchBoundary;  // seams.h

/// Horizon (the default) runs free placement up to 400 charts (its search is quadratic in
/// their number), the horizon beyond, and shelves, and keeps the tighter; Free and Boxes
/// run one alone.
enum class PackMethod { Boxes = 0, Horizon = 1, Free = 2 };

struct PackOptions {
    PackMethod method = PackMethod::Horizon;
    bool allowRotation = true;  ///< quarter turns
    /// Pixels of the target image (of one tile): the charts fill the unit square of (u,v) at
    /// square texels, so on a non-square image they are packed into a rectangle of its
    /// aspect (textureExtent) and stretched by it into (u,v).
    int textureWidth = 2048;
    int textureHeight = 2048;
    int marginPixels = 4;       ///< gap between charts (and to the border: half of it)
    int resolution = 512;       ///< horizon raster cells across the atlas (finer: tighter, slower)
    /// Free placement with rotation: each of the kAngledCharts largest charts is also tried
    /// turned by every (quarter turn / freeAngles), not only by quarter turns (1: quarter
    /// turns alone; packTurned adds 2 as a variant of its own).
    int freeAngles = 1;
    /// UDIM tiles: 1 is the unit square; N > 1 spreads the charts over N unit tiles in rows
    /// of kTilesPerRow (tile i at [i mod 10, i mod 10 + 1] × [i div 10, i div 10 + 1]: UDIM
    /// number 1001 + i) at one scale, each chart inside one tile with its margin from the
    /// tile's edges (free placement whatever the method; the texture size is one tile's).
    int tiles = 1;
};

/// An image's sides over its longer one: (1, 1) for a square, (1, 0.5) for 2048 × 1024
/// (sides below one pixel count as one). Packing space is [0, x] × [0, y] per tile, its
/// unit the image's longer side.
Eigen::Vector2d textureExtent(int width, int height);
inline Eigen::Vector2d textureExtent(const PackOptions& o) { return textureExtent(o.textureWidth, o.textureHeight); }

/// The charts, largest first, that PackOptions::freeAngles turns.
constexpr int kAngledCharts = 8;

/// UDIM tiles per row (Blender's numbering: 1001 … 1010, then 1011 above 1001), and the
/// most an atlas spreads over.
constexpr int kTilesPerRow = 10;
constexpr int kMaxTiles = 100;

/// One chart: its outline loops in chart space (any orientation: only their extremes
/// are used) and its area (patches of one chart may be mirrored relative to (u,v), so
/// signed loop areas do not add up to it).
struct ChartOutline {
    std::vector<std::vector<Eigen::Vector2d>> loops;
    double area = 0.0;
};

/// Each chart's outline in chart space: the boundary loops of its patches (`boundaries[p]`,
/// in (u,v)) through their textures, and its area (each patch's: its loops' signed areas,
/// holes subtracting, taken as a size). `chartOf[p]`: patch p's chart, 0 … charts − 1.
std::vector<ChartOutline> chartOutlines(const std::vector<TextureSurface>& textures,
                                        const std::vector<PatchBoundary>& boundaries, const std::vector<int>& chartOf,
                                        int charts);

struct PackedChart {
    double angle = 0.0;                         ///< radians, counter-clockwise, applied first
    int quarterTurns = 0;                       ///< counter-clockwise, applied next
    Eigen::Vector2d offset = Eigen::Vector2d::Zero();  ///< then added (chart units)
    Eigen::Vector2d lo, hi;                     ///< box in (u,v): in [0,1]² (or its tile)
    int tile = 0;                               ///< the UDIM tile it lies in (0: 1001)
};

struct PackResult {
    std::vector<PackedChart> charts;
    double scale = 1.0;        ///< atlas units (the image's longer side) per chart unit (after the offset)
    Eigen::Vector2d extent = Eigen::Vector2d::Ones();  ///< textureExtent: atlas units per (u,v) unit
    double efficiency = 0.0;   ///< Σ chart area / atlas area (of all its tiles)
};

/// The (u,v) of chart-space point p of chart k: scale · (quarter(k) angle(k) p + offset) / extent.
Eigen::Vector2d packedPoint(const PackResult& r, int chart, const Eigen::Vector2d& p);

/// `context`, when given, is checked for cancellation per chart placed (RunContext's Cancelled).
PackResult packCharts(const std::vector<ChartOutline>& charts, const PackOptions& options = {},
                      const RunContext* context = nullptr);

/// x turned counter-clockwise by the angle whose cosine and sine are c and s.
Eigen::Vector2d turned(const Eigen::Vector2d& x, double c, double s);

/// Packs the charts as they are and, where they may turn freely (strictness none), also
/// each turned to the angle of its smallest bounding box (3° steps over a quarter turn),
/// and then any long strip that would set the square's side by its length laid along the
/// diagonal, where it needs that length over √2 only and the others fill the corners
/// beside it, and the largest chart, where it spans half the square, turned by 45° more,
/// leaving its own corners to the others (among at most four charts, every 15°), and the
/// smallest boxes again with the largest charts free to turn by 45° each (freeAngles 2). The
/// packings run side by side; the tightest is kept (the first of equals),
/// with each chart's turn (before the packing's own quarter turns) in `angle`. The variants
/// run on `threads` workers.
PackResult packTurned(const std::vector<ChartOutline>& outlines, const PackOptions& options, int threads,
                      RunContext* context, std::vector<double>& angle);

/// Nesting on a strip of fixed width and open length (a material roll, in the caller's
/// units): the same raster and bottom-left placement as `Free` above, pieces largest
/// first, each offered in one or more orientations (its outlines already turned: the
/// caller decides which turns are allowed), keeping the strip as short as it can.
struct StripOptions {
    double width = 0.0;     ///< across the strip; pieces lie in [0, width]
    double gap = 0.0;       ///< at least this between any two pieces (0: they may touch)
    int cellsAcross = 600;  ///< raster cells across the width (finer: tighter, slower)
    int shuffles = 0;       ///< orders tried besides the three sorted ones (the largest first, a little shuffled)
};

struct StripPlacement {
    int candidate = 0;  ///< which of the piece's orientations
    Eigen::Vector2d offset = Eigen::Vector2d::Zero();  ///< added to that orientation's points
};

struct StripResult {
    std::vector<StripPlacement> pieces;
    double length = 0.0;      ///< along the strip, from 0 to the top of the highest piece
    double efficiency = 0.0;  ///< Σ piece area / (width × length)
    std::vector<int> tooWide; ///< pieces wider than the strip in every orientation (then nothing is placed)
    std::vector<double> neededWidth;  ///< for each of those, the strip width it needs
};

StripResult packStrip(const std::vector<std::vector<ChartOutline>>& candidates, const StripOptions& options,
                      const RunContext* context = nullptr);

}  // namespace nurbs_atlas
