#include "nurbs_atlas/options.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include "format.h"

namespace nurbs_atlas {
namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

/// The index of `s` (lower-cased) in `names`; InvalidInput naming `field` and the choices otherwise.
std::size_t choice(const std::string& field, const std::string& s, const std::vector<const char*>& names) {
    const std::string l = lower(s);
    for (std::size_t k = 0; k < names.size(); ++k)
        if (l == names[k]) return k;
    std::string expected;
    for (std::size_t k = 0; k < names.size(); ++k)
        expected += (k == 0 ? "'" : k + 1 == names.size() ? " or '" : ", '") + std::string(names[k]) + "'";
    throw InvalidInput({Problem{-1, {}, field, expected, "'" + s + "'"}});
}

}  // namespace

const std::vector<OptionRange>& atlasOptionRanges() {
    static const std::vector<OptionRange> ranges = {
        {"threshold", 0.001, 10.0, false, "the deformation every chart keeps, 0.1 for 10 %"},
        {"grid_cells", 0, 512, true, "flattening grid cells per direction, 0 for automatic"},
        {"texture_width", 16, 65536, true, "pixels across the atlas image, of each UDIM tile"},
        {"texture_height", 16, 65536, true, "pixels up the atlas image, of each UDIM tile"},
        {"texture_size", 16, 65536, true, "pixels across and up a square atlas image, of each UDIM tile"},
        {"margin", 0, 1024, true, "pixels between charts"},
        {"tiles", 1, kMaxTiles, true, "UDIM tiles"},
    };
    return ranges;
}

const OptionRange& atlasOptionRange(const std::string& name) {
    for (const OptionRange& r : atlasOptionRanges())
        if (name == r.name) return r;
    throw std::out_of_range("no atlas option '" + name + "'");
}

std::vector<Problem> checkOptions(const AtlasOptions& o) {
    std::vector<Problem> out;
    auto check = [&](const char* name, double v) {
        const OptionRange& r = atlasOptionRange(name);
        if (!(v >= r.lo && v <= r.hi) || (r.whole && v != std::floor(v)))
            out.push_back(Problem{-1, {}, name,
                                  std::string(r.whole ? "a whole number" : "a number") + " from " + detail::num(r.lo) + " to " +
                                      detail::num(r.hi) + " (" + r.meaning + ")",
                                  detail::num(v)});
    };
    check("threshold", o.charts.threshold);
    check("grid_cells", o.flatten.gridCells);
    check("texture_width", o.pack.textureWidth);
    check("texture_height", o.pack.textureHeight);
    check("margin", o.pack.marginPixels);
    check("tiles", o.pack.tiles);
    // The direction matters only where the strictness keeps it.
    if (!o.charts.direction.allFinite() || (o.charts.strictness != Strictness::None && o.charts.direction.norm() == 0.0))
        out.push_back(Problem{-1, {}, "direction", "a finite, non-zero 3D vector", "(" + detail::num(o.charts.direction.x()) +
                                                                                      ", " + detail::num(o.charts.direction.y()) +
                                                                                      ", " + detail::num(o.charts.direction.z()) + ")"});
    return out;
}

void checkOptionsOrThrow(const AtlasOptions& o) {
    std::vector<Problem> problems = checkOptions(o);
    if (!problems.empty()) throw InvalidInput(std::move(problems));
}

Strictness parseStrictness(const std::string& s) {
    return static_cast<Strictness>(choice("strictness", s, {"none", "weak", "strong"}));
}

PackMethod parsePackMethod(const std::string& s) {
    static const PackMethod methods[] = {PackMethod::Horizon, PackMethod::Boxes, PackMethod::Free};
    return methods[choice("pack", s, {"horizon", "boxes", "free"})];
}

FlattenSolver parseSolver(const std::string& s) {
    static const FlattenSolver solvers[] = {FlattenSolver::Newton, FlattenSolver::Paper};
    return solvers[choice("solver", s, {"newton", "paper"})];
}

}  // namespace nurbs_atlas
