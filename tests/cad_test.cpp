// CAD import through Open CASCADE: the embedded part (built with Open CASCADE in the
// test itself) everywhere, and the shared CAD models where ../shared is present.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "fixtures.h"
#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/cad.h"

using namespace nurbs_atlas;

namespace {

std::string tempPath(const std::string& name) {
    return (std::filesystem::temp_directory_path() / ("nurbs_atlas_test_" + name)).string();
}

/// The atlas of a CAD import on Open CASCADE's own mesh, checked independently.
UvCheck cadAtlasCheck(const CadImport& cad, AtlasResult& atlas) {
    atlas = buildAtlas(cad.model);
    return checkAtlasMesh(atlas, atlasMeshOf(tessellateCad(cad, 1e-3), atlas));
}

}  // namespace

TEST_CASE("the embedded CAD part: every face a trimmed NURBS patch, a clean atlas", "[cad]") {
    const std::string path = tempPath("part.brep");
    writeCadDemoPart(path);
    const CadImport cad = readCad(path);
    CHECK(cad.format == "BRep");
    CHECK(cad.faces == 11);  // 4 sides, 4 fillets, top, bottom, hole (Open CASCADE's count)
    CHECK(cad.skipped.empty());
    CHECK(static_cast<int>(cad.model.patches.size()) + static_cast<int>(cad.skipped.size()) == cad.faces);
    CHECK(cad.trimmedFaces >= 2);  // top and bottom: rounded outline with a hole
    CHECK(cad.model.metresPerUnit == 0.001);
    int reversed = 0;
    for (const Patch& p : cad.model.patches) reversed += p.reversed;
    CHECK(reversed > 0);  // Open CASCADE's solids have reversed faces
    AtlasResult atlas;
    const UvCheck c = cadAtlasCheck(cad, atlas);
    INFO("charts " << atlas.charts.size() << ", L2 " << atlas.overall.l2Stretch << ", overlaps " << c.overlapsWithinCharts
                   << "/" << c.overlapsBetweenCharts << ", flipped " << c.flipped << ", seam gap " << c.maxSeamGap);
    CHECK(atlas.charts.size() < cad.model.patches.size());
    CHECK(atlas.overall.l2Stretch < 1.01);
    CHECK(c.overlapsWithinCharts == 0);
    CHECK(c.overlapsBetweenCharts == 0);
    CHECK(c.flipped == 0);
    CHECK(c.seamPairs > 0);
    CHECK(c.maxSeamGap <= 1e-3);  // of the atlas
    std::filesystem::remove(path);
}

TEST_CASE("a file Open CASCADE cannot read gives a clear error naming it", "[cad]") {
    const std::string path = tempPath("broken.step");
    {
        std::ofstream f(path);
        f << "this is not STEP\n";
    }
    try {
        readCad(path);
        FAIL("expected InvalidInput");
    } catch (const InvalidInput& e) {
        const std::string msg = e.what();
        CHECK(msg.find(path) != std::string::npos);
        CHECK(msg.find("STEP") != std::string::npos);
    }
    CHECK_THROWS_AS(readCad(tempPath("missing.iges")), InvalidInput);
    CHECK_FALSE(isCadFile("model.bpt"));
    CHECK(isCadFile("PART.STP"));
    std::filesystem::remove(path);
}

TEST_CASE("KNOWN SHORTFALL: small shared CAD models give clean atlases", "[cad][shared][!mayfail]") {
    for (const char* name : {"occ22470.igs", "bug28366_fuselage.stp", "trj4_k1_geo-ac-214.stp"}) {
        const std::string path = fixtures::sharedModel(name);
        if (path.empty()) {
            WARN(std::string("../shared/data/models/") + name + " not found: skipped");
            continue;
        }
        const CadImport cad = readCad(path);
        CHECK(static_cast<int>(cad.model.patches.size()) + static_cast<int>(cad.skipped.size()) == cad.faces);
        AtlasResult atlas;
        const UvCheck c = cadAtlasCheck(cad, atlas);
        INFO(name << ": " << cad.faces << " faces, " << cad.skipped.size() << " skipped, " << atlas.charts.size()
                  << " charts, L2 " << atlas.overall.l2Stretch << ", overlaps " << c.overlapsWithinCharts << "/"
                  << c.overlapsBetweenCharts << ", flipped " << c.flipped << ", seam gap " << c.maxSeamGap);
        CHECK(cad.skipped.empty());
        CHECK(c.overlapsWithinCharts == 0);
        CHECK(c.overlapsBetweenCharts == 0);
        CHECK(c.flipped == 0);
    }
}
