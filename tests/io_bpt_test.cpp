#include <catch2/catch.hpp>

#include "fixtures.h"
#include "nurbs_atlas/io_bpt.h"

using namespace nurbs_atlas;
using Catch::Matchers::Contains;

TEST_CASE(".bpt: a bicubic and a biquadratic patch", "[bpt]") {
    std::string text = "2\n3 3\n";
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) text += std::to_string(i) + " " + std::to_string(j) + " 0.5\n";
    text += "2 2\n";
    for (int k = 0; k < 9; ++k) text += std::to_string(k / 3) + " " + std::to_string(k % 3) + " 2\n";
    const Model m = parseBpt(text, "t");
    REQUIRE(m.patches.size() == 2u);
    const NurbsSurface& s = m.patches[0].surface;
    CHECK(s.orderU == 4);
    CHECK(s.knotsU == std::vector<double>{0, 0, 0, 0, 1, 1, 1, 1});
    CHECK(s.point(3, 1) == Eigen::Vector3d(3, 1, 0.5));  // u = first index
    CHECK((s.evaluatePoint(0.25, 0.75) - Eigen::Vector3d(0.75, 2.25, 0.5)).norm() < 1e-14);
    CHECK(m.patches[1].surface.orderV == 3);
    CHECK(m.patches[1].name == "t 1");
    CHECK(validate(m).empty());
}

TEST_CASE(".bpt: bad text names the line", "[bpt][bad-input]") {
    CHECK_THROWS_WITH(parseBpt("", "t"), Contains("line 1") && Contains("number of patches") && Contains("end of file"));
    CHECK_THROWS_WITH(parseBpt("1\n3 3\n0 0 0\n0 0 x\n", "t"), Contains("line 4") && Contains("'0 0 x'"));
    CHECK_THROWS_WITH(parseBpt("1\n3 3\n0 0 0\n", "t"), Contains("line 4") && Contains("end of file"));
    CHECK_THROWS_WITH(parseBpt("1\n0 3\n", "t"), Contains("degrees from 1"));
    CHECK_THROWS_WITH(readBpt("/nonexistent/x.bpt"), Contains("cannot open"));
}

TEST_CASE(".bpt: the Newell teapot from ../shared", "[bpt][shared]") {
    const std::string path = fixtures::sharedModel("teapot.bpt");
    const Model m = readBpt(path);
    CHECK(m.patches.size() == 32u);
    for (const auto& p : validate(m)) UNSCOPED_INFO(p.message());
    // The teapot has degenerate patches at the lid top and bottom (collapsed edges), but none of zero area.
    CHECK(validate(m).empty());
}
