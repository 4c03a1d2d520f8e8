// The atlas options, checked once in the core (options.h) for every route.
#include <catch2/catch.hpp>

#include "nurbs_atlas/options.h"
#include "nurbs_atlas/shapes.h"

using namespace nurbs_atlas;

namespace {

/// The fields of the problems checkOptions finds in `o`.
std::vector<std::string> fields(const AtlasOptions& o) {
    std::vector<std::string> out;
    for (const Problem& p : checkOptions(o)) out.push_back(p.field);
    return out;
}

}  // namespace

TEST_CASE("options: the defaults pass, each value out of its range is named", "[options]") {
    CHECK(checkOptions(AtlasOptions{}).empty());
    using Fields = std::vector<std::string>;
    AtlasOptions o;
    o.charts.threshold = 0.0;
    CHECK(fields(o) == Fields{"threshold"});
    o.charts.threshold = std::nan("");
    CHECK(fields(o) == Fields{"threshold"});
    o = {};
    o.flatten.gridCells = 513;
    o.pack.textureWidth = 8;
    o.pack.textureHeight = 70000;
    o.pack.marginPixels = -1;
    o.pack.tiles = kMaxTiles + 1;
    CHECK(fields(o) == Fields{"grid_cells", "texture_width", "texture_height", "margin", "tiles"});
    // The message says what was expected and what came.
    o = {};
    o.pack.tiles = 0;
    const std::vector<Problem> p = checkOptions(o);
    REQUIRE(p.size() == 1);
    CHECK(p[0].message().find("from 1 to 100") != std::string::npos);
    CHECK(p[0].found == "0");
    // The direction counts only where the strictness keeps it.
    o = {};
    o.charts.direction = Eigen::Vector3d::Zero();
    o.charts.strictness = Strictness::None;
    CHECK(checkOptions(o).empty());
    o.charts.strictness = Strictness::Weak;
    CHECK(fields(o) == Fields{"direction"});
    // Every range is the table's: the ends pass.
    for (const OptionRange& r : atlasOptionRanges()) CHECK(r.lo <= r.hi);
    o = {};
    o.charts.threshold = atlasOptionRange("threshold").hi;
    o.pack.textureWidth = static_cast<int>(atlasOptionRange("texture_width").lo);
    o.pack.textureHeight = static_cast<int>(atlasOptionRange("texture_height").hi);
    CHECK(checkOptions(o).empty());
    CHECK_THROWS_AS(atlasOptionRange("no such option"), std::out_of_range);
}

TEST_CASE("options: buildAtlas refuses options out of range before any work", "[options]") {
    AtlasOptions o;
    o.pack.textureHeight = 4;
    try {
        buildAtlas(demoModel(), o);
        FAIL("no error");
    } catch (const InvalidInput& e) {
        REQUIRE(e.problems().size() == 1);
        CHECK(e.problems()[0].field == "texture_height");
    }
}

TEST_CASE("options: one parser per named choice, any case, the choices named when it fails", "[options]") {
    CHECK(parseStrictness("none") == Strictness::None);
    CHECK(parseStrictness("WEAK") == Strictness::Weak);
    CHECK(parseStrictness("Strong") == Strictness::Strong);
    CHECK(parsePackMethod("boxes") == PackMethod::Boxes);
    CHECK(parsePackMethod("HORIZON") == PackMethod::Horizon);
    CHECK(parsePackMethod("free") == PackMethod::Free);
    CHECK(parseSolver("paper") == FlattenSolver::Paper);
    CHECK(parseSolver("newton") == FlattenSolver::Newton);
    try {
        parseStrictness("hard");
        FAIL("no error");
    } catch (const InvalidInput& e) {
        REQUIRE(e.problems().size() == 1);
        CHECK(e.problems()[0].field == "strictness");
        CHECK(e.problems()[0].expected == "'none', 'weak' or 'strong'");
        CHECK(e.problems()[0].found == "'hard'");
    }
    CHECK_THROWS_AS(parsePackMethod("shelves"), InvalidInput);
    CHECK_THROWS_AS(parseSolver(""), InvalidInput);
}
