// libnest2d (Debian's libnest2d-dev: no-fit polygon placement with NLopt, the nester Cura
// uses) against our packers on the same pieces. A benchmark, not a test.
//
//   nurbs-atlas-bench-nesting [--roll-width MM] [--gap MM] MODEL[:MM_PER_UNIT]...
//     the sewing pattern nested on a roll: the same roll, gap and turns; strip length used,
//     yield and time.
//   nurbs-atlas-bench-nesting --atlas [--rotations N] MODEL...
//     the atlas: the charts (strictness none) packed into the smallest square, with the
//     atlas's margin (4 px of 2048), at N turns (default 4: quarter turns) against our
//     packing of the same charts; packing efficiency and time.
//
// MODEL is a .bpt file (millimetres per unit after the colon, default 1000), `demo`, or a
// CAD file (STEP, IGES, BRep) where the build has Open CASCADE.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <libnest2d/libnest2d.hpp>

#include "nurbs_atlas/atlas.h"
#ifdef NURBS_ATLAS_HAS_CAD
#include "nurbs_atlas/cad.h"
#endif
#include "nurbs_atlas/io_bpt.h"
#include "nurbs_atlas/pattern.h"
#include "nurbs_atlas/shapes.h"

using namespace nurbs_atlas;

namespace {

constexpr double kUnits = 1000.0;  // libnest2d's integer units per mm
constexpr double kPi = 3.14159265358979323846;

double seconds(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

ClipperLib::Path toPath(const std::vector<Eigen::Vector2d>& loop, double turn, bool reverse) {
    ClipperLib::Path p;
    const double c = std::cos(turn), s = std::sin(turn);
    for (const auto& q : loop)
        p.emplace_back(static_cast<ClipperLib::cInt>(std::llround((c * q.x() - s * q.y()) * kUnits)),
                       static_cast<ClipperLib::cInt>(std::llround((s * q.x() + c * q.y()) * kUnits)));
    if (reverse) std::reverse(p.begin(), p.end());
    p.push_back(p.front());
    return p;
}

/// A piece (its cut lines, the largest the outer one) as a libnest2d item, turned by `turn` (radians).
libnest2d::Item itemOf(const PatternPiece& p, double turn) {
    ClipperLib::Polygon poly;
    std::size_t outer = 0;
    double big = 0.0;
    for (std::size_t k = 0; k < p.cutLine.size(); ++k) {
        double a = 0.0;
        const auto& l = p.cutLine[k];
        for (std::size_t i = 0; i < l.size(); ++i) a += l[i].x() * l[(i + 1) % l.size()].y() - l[(i + 1) % l.size()].x() * l[i].y();
        if (a > big) big = a, outer = k;
    }
    poly.Contour = toPath(p.cutLine[outer], turn, true);  // libnest2d's outer loops are clockwise
    for (std::size_t k = 0; k < p.cutLine.size(); ++k)
        if (k != outer) poly.Holes.push_back(toPath(p.cutLine[k], turn, true));
    return libnest2d::Item(poly);
}

struct Nested {
    double length = 0.0, yield = 0.0, seconds = 0.0;
    bool allPlaced = true;
};

/// libnest2d on the pieces (turned first so that the grain points along the roll when
/// `grainTurns`), one bin as wide as the roll and long enough for all, the pile kept low.
Nested libnest2dStrip(const Pattern& atlasLayout, double width, double gap, Strictness s) {
    std::vector<libnest2d::Item> items;
    double area = 0.0, height = 0.0;
    for (const PatternPiece& p : atlasLayout.pieces) {
        // The grain along +y for strong (then 0° or 180°); any turn of 15° steps for none.
        const Eigen::Vector2d g = p.grainTo - p.grainFrom;
        const double turn = s == Strictness::None ? 0.0 : 0.5 * kPi - std::atan2(g.y(), g.x());
        items.push_back(itemOf(p, turn));
        area += p.cutArea;
        const auto bb = items.back().boundingBox();
        height += (bb.maxCorner().Y - bb.minCorner().Y) / kUnits + gap;
    }
    libnest2d::NestConfig<libnest2d::NfpPlacer, libnest2d::FirstFitSelection> cfg;
    cfg.placer_config.rotations.clear();
    if (s == Strictness::None)
        for (int k = 0; k < 24; ++k) cfg.placer_config.rotations.push_back(k * kPi / 12);
    else
        cfg.placer_config.rotations = {0.0, kPi};
    cfg.placer_config.parallel = false;
    const libnest2d::Box bin(libnest2d::Point(0, 0),
                             libnest2d::Point(static_cast<ClipperLib::cInt>(width * kUnits),
                                              static_cast<ClipperLib::cInt>(height * kUnits)));
    // Keep the pile short along the roll: its extent in y with the candidate, then the
    // candidate's left; outside the roll's width, by how far (the placer keeps only
    // positions inside the bin, and its search must be steered back in).
    const double W = width * kUnits, H = height * kUnits;
    auto pile = std::make_shared<std::pair<double, double>>(0.0, 0.0);  // bottom, top; empty when equal
    cfg.placer_config.before_packing = [pile](const auto&, const auto& packed, const auto&) {
        double lo = 1e300, hi = -1e300;
        for (const auto& it : packed) {
            const auto bb = it.get().boundingBox();
            lo = std::min(lo, static_cast<double>(bb.minCorner().Y));
            hi = std::max(hi, static_cast<double>(bb.maxCorner().Y));
        }
        *pile = lo <= hi ? std::make_pair(lo, hi) : std::make_pair(0.0, 0.0);
    };
    cfg.placer_config.object_function = [W, H, pile](const libnest2d::Item& item) {
        const auto bb = item.boundingBox();
        const double x0 = bb.minCorner().X, y0 = bb.minCorner().Y, x1 = bb.maxCorner().X, y1 = bb.maxCorner().Y;
        const double lo = pile->first < pile->second ? std::min(pile->first, y0) : y0;
        const double hi = pile->first < pile->second ? std::max(pile->second, y1) : y1;
        const double out = std::max(0.0, -x0) + std::max(0.0, x1 - W) + std::max(0.0, -y0) + std::max(0.0, y1 - H);
        return (hi - lo) / H + 1e-3 * x0 / W + 1e-4 * y0 / H + (out > 0.0 ? 10.0 + out / W : 0.0);
    };
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t bins = libnest2d::nest(items, bin, static_cast<libnest2d::Coord>(gap * kUnits), cfg);
    Nested r;
    r.seconds = seconds(t0);
    double top = 0.0, bottom = 1e300;
    for (const auto& it : items) {
        if (it.binId() != 0) r.allPlaced = false;
        const auto bb = it.boundingBox();
        top = std::max(top, bb.maxCorner().Y / kUnits);
        bottom = std::min(bottom, bb.minCorner().Y / kUnits);
    }
    r.allPlaced = r.allPlaced && bins == 1;
    r.length = top - std::min(bottom, top);
    r.yield = r.length > 0 ? area / (width * r.length) : 0.0;
    return r;
}

Model readModel(const std::string& path) {
    if (path == "demo") return splitClosedPatches(demoModel(), 4);
#ifdef NURBS_ATLAS_HAS_CAD
    if (isCadFile(path)) return readCad(path).model;
#endif
    return readBpt(path);
}

struct Square {
    double efficiency = 0.0, seconds = 0.0, lastSeconds = 0.0;
    int nests = 0;
};

/// libnest2d's smallest square for the pieces: one bin of side s, the gap `marginFraction`
/// of s, the side halved down between a fit and a misfit to 1 % (the pieces turned by any
/// of `rotations` steps of a full turn). Starts from `guess` (our side) and its bounds.
Square libnest2dSquare(const Pattern& layout, double area, double guess, double marginFraction, int rotations) {
    libnest2d::NestConfig<libnest2d::NfpPlacer, libnest2d::FirstFitSelection> cfg;
    cfg.placer_config.rotations.clear();
    for (int k = 0; k < rotations; ++k) cfg.placer_config.rotations.push_back(k * 2 * kPi / rotations);
    cfg.placer_config.alignment = libnest2d::NfpPlacer::Config::Alignment::BOTTOM_LEFT;
    cfg.placer_config.parallel = true;  // both cores, as ours
    Square r;
    auto fits = [&](double side) {
        std::vector<libnest2d::Item> items;
        for (const PatternPiece& p : layout.pieces) items.push_back(itemOf(p, 0.0));
        const auto c = static_cast<ClipperLib::cInt>(side * kUnits);
        const auto t0 = std::chrono::steady_clock::now();
        const std::size_t bins = libnest2d::nest(items, libnest2d::Box(libnest2d::Point(0, 0), libnest2d::Point(c, c)),
                                                 static_cast<libnest2d::Coord>(marginFraction * side * kUnits), cfg);
        r.lastSeconds = seconds(t0);
        r.seconds += r.lastSeconds;
        ++r.nests;
        bool one = bins == 1;
        for (const auto& it : items) one = one && it.binId() == 0;
        return one;
    };
    double hi = guess, lo = std::sqrt(area);
    while (!fits(hi)) {
        lo = hi;
        hi *= 1.15;
        if (r.nests > 12) return r;  // fits nowhere near ours
    }
    while (hi > 1.01 * lo) {
        const double mid = 0.5 * (lo + hi);
        if (fits(mid)) hi = mid;
        else lo = mid;
    }
    r.efficiency = area / (hi * hi);
    return r;
}

int runAtlas(const std::vector<std::string>& models, int rotations) {
    std::printf("| model | charts | ours: efficiency | s | libnest2d (%d turns): efficiency | s, last nest | s, all %s |\n",
                rotations, "nests");
    std::printf("|---|---|---|---|---|---|---|\n");
    for (const std::string& path : models) {
        Model model = readModel(path);
        AtlasOptions ao;
        ao.charts.strictness = Strictness::None;
        const AtlasResult atlas = buildAtlas(model, ao);
        PatternOptions po;
        po.strictness = Strictness::None;
        const Pattern layout = buildPattern(model, atlas, po);
        double area = 0.0;
        for (const PatternPiece& p : layout.pieces) area += p.cutArea;
        // Our side in the pattern's mm: the atlas's unit square.
        const double side = 1000.0 * model.metresPerUnit / atlas.atlasScale;
        const double margin = static_cast<double>(ao.pack.marginPixels) / ao.pack.textureWidth;
        const Square theirs = libnest2dSquare(layout, area, side, margin, rotations);
        const std::string name = path.substr(path.find_last_of('/') + 1);
        std::printf("| %s | %zu | %.3f | %.2f | %.3f%s | %.2f | %.1f (%d) |\n", name.c_str(), atlas.charts.size(),
                    atlas.packingEfficiency, atlas.seconds.pack, theirs.efficiency,
                    theirs.efficiency > 0 ? "" : " (not within 1.15^12 of ours)", theirs.lastSeconds, theirs.seconds,
                    theirs.nests);
        std::fflush(stdout);
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    double width = 900.0, gap = 5.0;
    int rotations = 4;
    bool atlas = false;
    std::vector<std::string> models;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--roll-width") && i + 1 < argc) width = std::stod(argv[++i]);
        else if (!std::strcmp(argv[i], "--gap") && i + 1 < argc) gap = std::stod(argv[++i]);
        else if (!std::strcmp(argv[i], "--rotations") && i + 1 < argc) rotations = std::max(1, std::stoi(argv[++i]));
        else if (!std::strcmp(argv[i], "--atlas")) atlas = true;
        else models.push_back(argv[i]);
    }
    if (models.empty()) {
        std::fprintf(stderr, "usage: nurbs-atlas-bench-nesting [--roll-width MM] [--gap MM] MODEL[:MM_PER_UNIT]...\n"
                             "       nurbs-atlas-bench-nesting --atlas [--rotations N] MODEL...\n");
        return 2;
    }
    if (atlas) return runAtlas(models, rotations);
    std::printf("| model | strictness | pieces | ours: length mm | yield | s | libnest2d: length mm | yield | s |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    for (const std::string& spec : models) {
        const std::size_t colon = spec.rfind(':');
        const std::string path = colon == std::string::npos ? spec : spec.substr(0, colon);
        const double mmPerUnit = colon == std::string::npos ? 1000.0 : std::stod(spec.substr(colon + 1));
        Model model = readModel(path);
        model.metresPerUnit = mmPerUnit / 1000.0;
        for (Strictness s : {Strictness::Strong, Strictness::None}) {
            AtlasOptions ao;
            ao.charts.strictness = s;
            const AtlasResult atlas = buildAtlas(model, ao);
            PatternOptions po;
            po.strictness = s;
            po.direction = ao.charts.direction;
            const Pattern layout = buildPattern(model, atlas, po);
            po.rollWidthMm = width;
            po.gapMm = gap;
            const auto t0 = std::chrono::steady_clock::now();
            const Pattern ours = buildPattern(model, atlas, po);
            const double oursSeconds = seconds(t0);
            const Nested theirs = libnest2dStrip(layout, width, gap, s);
            const std::string name = path.substr(path.find_last_of('/') + 1);
            std::printf("| %s | %s | %zu | %.0f | %.3f | %.2f | %.0f%s | %.3f | %.2f |\n", name.c_str(),
                        s == Strictness::None ? "none" : "strong", ours.pieces.size(), ours.length, ours.yield,
                        oursSeconds, theirs.length, theirs.allPlaced ? "" : " (not all placed)", theirs.yield,
                        theirs.seconds);
            std::fflush(stdout);
        }
    }
    return 0;
}
