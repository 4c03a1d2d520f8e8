// The sewing pattern at true size.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "fixtures.h"
#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/pattern.h"

using namespace nurbs_atlas;

TEST_CASE("the sewing pattern: true size, cut seams labelled on both sides, inner borders dashed", "[pattern]") {
    Model cyl = cylinderPatches(0.5, 1.0, 4);
    cyl.metresPerUnit = 0.1;  // 1 unit = 100 mm: circumference 2π·0.5 units = 314 mm
    const AtlasResult a = buildAtlas(cyl);
    const std::string svg = sewingPatternSvg(cyl, a);
    REQUIRE(svg.rfind("<svg", 0) == 0);
    // One cut seam: its label twice (one per side), plus notches.
    std::size_t count = 0;
    for (std::size_t at = svg.find(">A</text>"); at != std::string::npos; at = svg.find(">A</text>", at + 1)) ++count;
    CHECK(count == 2);
    CHECK(svg.find(">B</text>") == std::string::npos);
    CHECK(svg.find("stroke-dasharray") != std::string::npos);  // the three sewn seams inside the piece
    // The drawing spans the atlas: at least the strip's true length of 314 mm.
    const std::size_t w = svg.find("width=\"");
    const double width = std::stod(svg.substr(w + 7));
    CHECK(width >= 314.0);
    CHECK(width <= 1.0 / a.atlasScale * 100.0 + 2 * 10.0 + 1e-2);  // the atlas side in mm plus the margins (3 decimals)
    const std::string png = layoutPng(a, 64);
    REQUIRE(png.size() > 64 * 64 * 3);
    CHECK(png.substr(1, 3) == "PNG");
    CHECK(png.substr(12, 4) == "IHDR");
}

