#pragma once
// What every sewing pattern must satisfy, for the pattern tests on any model: the DXF read
// back through dxflib's own reader, the nesting's gaps, bounds and turns.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <dxflib/dl_creationadapter.h>
#include <dxflib/dl_dxf.h>

#include "nurbs_atlas/pattern.h"
#include "polygon.h"

namespace pattern_checks {

using namespace nurbs_atlas;

/// What dxflib's reader finds in a DXF file.
struct DxfContents : DL_CreationAdapter {
    struct Polyline {
        std::string layer;
        bool closed = false;
        std::vector<Eigen::Vector2d> points;
    };
    std::vector<std::string> layers;
    std::vector<Polyline> polylines;
    std::map<std::string, int> lines, texts;  // per layer
    std::vector<std::string> names;           // texts on NAMES
    int units = -1;

    void addLayer(const DL_LayerData& d) override { layers.push_back(d.name); }
    void addPolyline(const DL_PolylineData& d) override {
        polylines.push_back({attributes.getLayer(), (d.flags & 1) != 0, {}});
    }
    void addVertex(const DL_VertexData& d) override {
        if (!polylines.empty()) polylines.back().points.emplace_back(d.x, d.y);
    }
    void addLine(const DL_LineData&) override { ++lines[attributes.getLayer()]; }
    void addText(const DL_TextData& d) override {
        ++texts[attributes.getLayer()];
        if (attributes.getLayer() == "NAMES") names.push_back(d.text);
    }
    void setVariableInt(const std::string& key, int value, int) override {
        if (key == "$INSUNITS") units = value;
    }
};

inline DxfContents readDxf(const std::string& path) {
    DxfContents c;
    DL_Dxf dxf;
    REQUIRE(dxf.in(path, &c));
    return c;
}

/// A DXF file as its (group code, value) pairs.
inline std::vector<std::pair<int, std::string>> dxfPairs(const std::string& path) {
    std::ifstream in(path);
    std::vector<std::pair<int, std::string>> out;
    for (std::string code, value; std::getline(in, code) && std::getline(in, value);) {
        auto trim = [](std::string t) {
            t.erase(0, t.find_first_not_of(" \r"));
            t.erase(t.find_last_not_of(" \r") + 1);
            return t;
        };
        out.emplace_back(std::stoi(trim(code)), trim(value));
    }
    return out;
}

inline double segmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                              const Eigen::Vector2d& d) {
    auto pointSeg = [](const Eigen::Vector2d& p, const Eigen::Vector2d& s0, const Eigen::Vector2d& s1) {
        const Eigen::Vector2d e = s1 - s0;
        const double t = e.squaredNorm() > 0 ? std::clamp((p - s0).dot(e) / e.squaredNorm(), 0.0, 1.0) : 0.0;
        return (s0 + t * e - p).norm();
    };
    auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
    const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a), d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
    if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0))) return 0.0;  // crossing
    return std::min({pointSeg(a, c, d), pointSeg(b, c, d), pointSeg(c, a, b), pointSeg(d, a, b)});
}

/// The least distance between two regions' boundaries, 0 when one reaches into the other.
inline double regionDistance(const detail::Region2& A, const detail::Region2& B) {
    if (!A.empty() && !A[0].empty() && detail::insideRegion(B, A[0][0])) return 0.0;
    if (!B.empty() && !B[0].empty() && detail::insideRegion(A, B[0][0])) return 0.0;
    double best = 1e300;
    for (const auto& la : A)
        for (std::size_t i = 0; i < la.size(); ++i)
            for (const auto& lb : B)
                for (std::size_t j = 0; j < lb.size(); ++j)
                    best = std::min(best, segmentDistance(la[i], la[(i + 1) % la.size()], lb[j], lb[(j + 1) % lb.size()]));
    return best;
}

/// A nested pattern: pieces inside the roll, `gap` apart, grains turned within the bound.
inline void checkNesting(const Pattern& pat, double width, double gap, Strictness s) {
    REQUIRE(pat.nested);
    CHECK(pat.width == width);
    std::vector<detail::Box2> boxes;
    for (const auto& p : pat.pieces) {
        const detail::Box2 b = detail::regionBox(p.cutLine);
        CHECK(b.lo.x() >= -1e-6);
        CHECK(b.hi.x() <= width + 1e-6);
        CHECK(b.lo.y() >= -1e-6);
        CHECK(b.hi.y() <= pat.length + 1e-6);
        boxes.push_back(b);
        const double t = std::abs(p.grainTurn), off = std::min(t, M_PI - t);  // from along or against the roll
        if (s == Strictness::Strong) CHECK(off < 1e-9);
        if (s == Strictness::Weak) CHECK(off <= p.alpha + 1e-9);
    }
    int close = 0;
    for (std::size_t i = 0; i < pat.pieces.size(); ++i)
        for (std::size_t j = i + 1; j < pat.pieces.size(); ++j) {
            detail::Box2 bi = boxes[i];
            bi.lo -= Eigen::Vector2d::Constant(gap);
            bi.hi += Eigen::Vector2d::Constant(gap);
            if (!bi.overlaps(boxes[j])) continue;
            const double d = regionDistance(pat.pieces[i].cutLine, pat.pieces[j].cutLine);
            if (d < gap * (1 - 1e-6)) {
                ++close;
                UNSCOPED_INFO(pat.pieces[i].name << " and " << pat.pieces[j].name << " are " << d << " mm apart");
            }
        }
    CHECK(close == 0);
    double cut = 0;
    for (const auto& p : pat.pieces) cut += p.cutArea;
    CHECK(pat.yield == Approx(cut / (pat.width * pat.length)));
}

/// The DXF of a pattern read back: one set of closed CUT loops per piece with the piece's
/// area, named pieces, the layers stated.
inline void checkDxf(const Pattern& pat, const std::string& path) {
    const DxfContents c = readDxf(path);
    CHECK(c.units == 4);
    for (const char* l : {"CUT", "SEW", "SEWN", "NOTCHES", "LABELS", "GRAIN", "NAMES"})
        CHECK(std::count(c.layers.begin(), c.layers.end(), l) == 1);
    std::size_t cutLoops = 0;
    for (const auto& p : pat.pieces) cutLoops += p.cutLine.size();
    std::vector<detail::Loop2> cut;
    for (const auto& pl : c.polylines)
        if (pl.layer == "CUT") {
            CHECK(pl.closed);
            cut.push_back(pl.points);
        }
    CHECK(cut.size() == cutLoops);
    CHECK(c.names.size() == pat.pieces.size());
    for (std::size_t k = 0; k < pat.pieces.size() && k < c.names.size(); ++k) CHECK(c.names[k] == pat.pieces[k].name);
    // Loops come piece by piece, in order: their areas add up to each piece's.
    std::size_t at = 0;
    for (const auto& p : pat.pieces) {
        detail::Region2 r(cut.begin() + static_cast<long>(std::min(at, cut.size())),
                          cut.begin() + static_cast<long>(std::min(at + p.cutLine.size(), cut.size())));
        at += p.cutLine.size();
        CHECK(detail::regionArea(r) == Approx(p.cutArea).epsilon(1e-6));
    }
    CHECK(c.lines.count("GRAIN"));
    CHECK(c.texts.count("LABELS") == (pat.cutSeams > 0 ? 1u : 0u));
}

}  // namespace pattern_checks
