// The sewing pattern at true size: pieces, DXF, nesting on a roll, seam allowance.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "fixtures.h"
#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/errors.h"
#include "nurbs_atlas/io_bpt.h"
#include "nurbs_atlas/pattern.h"
#include "nurbs_atlas/shapes.h"
#include "pattern_checks.h"

#include <png.h>

using namespace nurbs_atlas;
using namespace fixtures;
using pattern_checks::checkDxf;
using pattern_checks::checkNesting;

namespace {

std::string outPath(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() / "nurbs_atlas_pattern_test";
    std::filesystem::create_directories(dir);
    return (dir / name).string();
}

/// A flat square of `side` mm (1 model unit = 1 mm).
Model flatSquare(double side) {
    Model m;
    m.patches.push_back(patchOf(bicubic([&](double u, double v) { return Eigen::Vector3d(side * u, side * v, 0.0); }),
                                "square"));
    m.metresPerUnit = 0.001;
    return m;
}

struct Decoded {
    int width = 0, height = 0;
    long coloured = 0;  ///< pixels that are not white
};

Decoded decodePng(const std::string& bytes) {
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    REQUIRE(png_image_begin_read_from_memory(&image, bytes.data(), bytes.size()));
    image.format = PNG_FORMAT_RGB;
    std::vector<unsigned char> rgb(PNG_IMAGE_SIZE(image));
    REQUIRE(png_image_finish_read(&image, nullptr, rgb.data(), 0, nullptr));
    Decoded d{static_cast<int>(image.width), static_cast<int>(image.height), 0};
    for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) d.coloured += !(rgb[i] == 255 && rgb[i + 1] == 255 && rgb[i + 2] == 255);
    return d;
}

detail::Box2 boxOf(const std::vector<std::vector<Eigen::Vector2d>>& loops) { return detail::regionBox(loops); }

/// The extent of the path data of the first <path ... d="..."> after `after` in an SVG.
Eigen::Vector2d svgPathExtent(const std::string& svg, const std::string& after) {
    const std::size_t g = svg.find(after);
    REQUIRE(g != std::string::npos);
    const std::size_t d = svg.find(" d=\"", g);
    const std::size_t end = svg.find('"', d + 4);
    std::string data = svg.substr(d + 4, end - d - 4);
    for (char& ch : data)
        if (ch == 'M' || ch == 'L' || ch == 'Z') ch = ' ';
    std::istringstream in(data);
    detail::Box2 b;
    for (double x, y; in >> x >> y;) b.add({x, y});
    return b.hi - b.lo;
}

}  // namespace

TEST_CASE("a 100 mm square patch is a 100 mm square piece in the DXF and the SVG", "[pattern]") {
    const Model m = flatSquare(100.0);
    const AtlasResult a = buildAtlas(m);
    const Pattern pat = buildPattern(m, a);
    REQUIRE(pat.pieces.size() == 1);
    REQUIRE(pat.pieces[0].sewLine.size() == 1);
    const detail::Box2 b = boxOf(pat.pieces[0].sewLine);
    CHECK(b.hi.x() - b.lo.x() == Approx(100.0).epsilon(1e-3));
    CHECK(b.hi.y() - b.lo.y() == Approx(100.0).epsilon(1e-3));
    CHECK(pat.pieces[0].area == Approx(1e4).epsilon(2e-3));
    const std::string path = outPath("square.dxf");
    writePatternDxf(pat, path);
    const auto dxf = pattern_checks::readDxf(path);
    int cut = 0;
    for (const auto& pl : dxf.polylines) {
        if (pl.layer != "CUT") continue;
        ++cut;
        detail::Box2 r;
        for (const auto& q : pl.points) r.add(q);
        CHECK(r.hi.x() - r.lo.x() == Approx(100.0).epsilon(1e-3));
        CHECK(r.hi.y() - r.lo.y() == Approx(100.0).epsilon(1e-3));
    }
    CHECK(cut == 1);
    checkDxf(pat, path);
    // Regression: the dimension style's text style (group 340) pointed at no handle — dxflib
    // knows the handle of a style named "Standard" only, and wrote an unset value (a different
    // file on every run). It is the handle (group 5) of the STYLE record.
    const auto pairs = pattern_checks::dxfPairs(path);
    std::string styleHandle, dimTextStyle, record;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
        const auto& [code, value] = pairs[i];
        if (code == 0) record = value;
        if (code == 5 && record == "STYLE")
            for (std::size_t j = i + 1; j < i + 6 && j < pairs.size(); ++j)
                if (pairs[j].first == 2 && pairs[j].second == "Standard") styleHandle = value;
        if (code == 340 && record == "DIMSTYLE") dimTextStyle = value;
    }
    CHECK(!styleHandle.empty());
    CHECK(dimTextStyle == styleHandle);
    const Eigen::Vector2d e = svgPathExtent(patternSvg(pat), "id=\"chart0\"");
    CHECK(e.x() == Approx(100.0).epsilon(1e-3));
    CHECK(e.y() == Approx(100.0).epsilon(1e-3));
    // The drawing: the atlas' side (the square and the packing's margin) and two 10 mm margins.
    CHECK(pat.width > 100.0);
    CHECK(pat.width < 105.0);
    char width[40];
    std::snprintf(width, sizeof width, "width=\"%.3fmm\"", pat.width + 20.0);
    CHECK(patternSvg(pat).find(width) != std::string::npos);
}

TEST_CASE("a 10 mm seam allowance on a 100 mm square gives a 120 mm square with mitred corners", "[pattern]") {
    const Model m = flatSquare(100.0);
    const AtlasResult a = buildAtlas(m);
    PatternOptions o;
    o.seamAllowanceMm = 10.0;
    o.rollWidthMm = 200.0;
    const Pattern pat = buildPattern(m, a, o);
    REQUIRE(pat.pieces[0].cutLine.size() == 1);
    const detail::Box2 cut = boxOf(pat.pieces[0].cutLine), sew = boxOf(pat.pieces[0].sewLine);
    // Turned on the roll (strictness none): compare sizes along the square's own sides.
    const double turn = pat.pieces[0].rotation;
    const double c = std::abs(std::cos(turn)), s = std::abs(std::sin(turn));
    CHECK(std::min(c, s) < 1e-9);  // the square's narrowest turn is square to the roll
    CHECK(cut.hi.x() - cut.lo.x() == Approx(120.0).epsilon(1e-3));
    CHECK(cut.hi.y() - cut.lo.y() == Approx(120.0).epsilon(1e-3));
    CHECK(pat.pieces[0].cutArea == Approx(120.0 * 120.0).epsilon(3e-3));  // mitred: the corners stay square
    CHECK(sew.hi.x() - sew.lo.x() == Approx(100.0).epsilon(1e-3));
    CHECK((0.5 * (cut.lo + cut.hi) - 0.5 * (sew.lo + sew.hi)).norm() < 0.05);  // centred on the sewing line
    const std::string svg = patternSvg(pat);
    CHECK(svg.find("seam allowance 10.000 mm") != std::string::npos);
    writePatternDxf(pat, outPath("square_allowance.dxf"));
    checkDxf(pat, outPath("square_allowance.dxf"));
}

TEST_CASE("the sewing pattern: one piece per chart, cut seams labelled on both sides, inner borders dashed", "[pattern]") {
    Model cyl = cylinderPatches(0.5, 1.0, 4);
    cyl.metresPerUnit = 0.1;  // 1 unit = 100 mm: circumference 2π·0.5 units = 314 mm
    const AtlasResult a = buildAtlas(cyl);
    REQUIRE(a.charts.size() == 1);
    const Pattern pat = buildPattern(cyl, a);
    REQUIRE(pat.pieces.size() == 1);
    // Four patches sewn along three seams: one loop, no slivers left between them.
    CHECK(pat.pieces[0].sewLine.size() == 1);
    CHECK(pat.pieces[0].area == Approx(pat.pieces[0].patchArea).epsilon(1e-3));
    CHECK(pat.pieces[0].area == Approx(2 * M_PI * 50.0 * 100.0).epsilon(0.02));  // the cylinder's 3D area, mm²
    CHECK(pat.cutSeams == 1);
    REQUIRE(pat.seamLabels.size() == 2);
    CHECK(pat.seamLabels[0].text == "A");
    CHECK(pat.seamLabels[1].text == "A");
    for (const auto& l : pat.seamLabels) CHECK(detail::insideRegion(pat.pieces[0].sewLine, l.at));
    CHECK(pat.notches.size() == 4);  // two per side beside the label
    CHECK(pat.sewnBorders.size() == 3);
    const std::string svg = patternSvg(pat);
    REQUIRE(svg.rfind("<svg", 0) == 0);
    std::size_t count = 0;
    for (std::size_t at = svg.find(">A</text>"); at != std::string::npos; at = svg.find(">A</text>", at + 1)) ++count;
    CHECK(count == 2);
    CHECK(svg.find("stroke-dasharray") != std::string::npos);
    CHECK(svg.find("data-name=\"chart 0\"") != std::string::npos);
    // The pictures decode (libpng's reader) to their size, with the chart's colour on them.
    const auto layout = decodePng(layoutPng(a, 64));
    CHECK(layout.width == 64);
    CHECK(layout.height == 64);
    CHECK(layout.coloured > 0.2 * 64 * 64);
    const auto roll = decodePng(patternPng(pat, 200));
    CHECK(roll.width == 200);
    CHECK(roll.coloured > 0.1 * 200 * roll.height);
}

TEST_CASE("a roll narrower than a piece at every allowed turn is refused, naming the piece", "[pattern]") {
    const Model m = flatSquare(100.0);
    const AtlasResult a = buildAtlas(m);
    PatternOptions o;
    o.rollWidthMm = 90.0;
    o.strictness = Strictness::Strong;
    try {
        buildPattern(m, a, o);
        FAIL("no error");
    } catch (const InvalidInput& e) {
        const std::string msg = e.what();
        CHECK(msg.find("roll width") != std::string::npos);
        CHECK(msg.find("chart 0") != std::string::npos);
        CHECK(msg.find("100.0 mm") != std::string::npos);
        CHECK(msg.find("found 90.0 mm") != std::string::npos);
    }
    o.rollWidthMm = 100.5;
    CHECK(buildPattern(m, a, o).pieces.size() == 1);
}

TEST_CASE("the teapot and the demo as DXF and nested on a roll: gaps, roll edges and grain turns", "[pattern][shared]") {
    const std::string teapot = sharedModel("teapot.bpt");
    struct Case {
        Model model;
        double roll;
    };
    Model tp = readBpt(teapot);
    tp.metresPerUnit = 0.1;  // a teapot 30 cm across
    const Case cases[] = {{splitClosedPatches(demoModel(), 4), 6000.0}, {tp, 900.0}};
    for (const Case& cs : cases)
        for (Strictness s : {Strictness::Strong, Strictness::Weak, Strictness::None}) {
            AtlasOptions ao;
            ao.charts.strictness = s;
            const AtlasResult a = buildAtlas(cs.model, ao);
            PatternOptions o;
            o.strictness = s;
            o.rollWidthMm = cs.roll;
            o.gapMm = 4.0;
            o.seamAllowanceMm = s == Strictness::Weak ? 8.0 : 0.0;
            const Pattern pat = buildPattern(cs.model, a, o);
            INFO("strictness " << static_cast<int>(s) << ", " << cs.model.patches.size() << " patches");
            REQUIRE(pat.pieces.size() == a.charts.size());
            checkNesting(pat, o.rollWidthMm, o.gapMm, s);
            // Each piece holds its patches' area: the union closes the sewn gaps without
            // adding to them, and the flattening's area distortion bounds it against 3D.
            for (const auto& piece : pat.pieces) {
                CHECK(piece.area == Approx(piece.patchArea).epsilon(2e-3));
                double area3D = 0.0, worst = 1.0;
                for (int p : piece.patches) {
                    area3D += a.patches[p].metrics.area3D * std::pow(1000.0 * cs.model.metresPerUnit, 2);
                    worst = std::max(worst, a.patches[p].metrics.areaMax);
                }
                CHECK(piece.area <= area3D * worst * 1.01);
                CHECK(piece.area >= area3D / worst / 1.01);
            }
            CHECK(pat.yield > 0.3);
            const std::string path = outPath("nested_" + std::to_string(cs.model.patches.size()) + "_" +
                                             std::to_string(static_cast<int>(s)) + ".dxf");
            writePatternDxf(pat, path);
            checkDxf(pat, path);
        }
}
