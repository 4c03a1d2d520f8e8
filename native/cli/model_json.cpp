#include "model_json.h"

#include <nlohmann/json.hpp>

#include "nurbs_atlas/errors.h"

namespace nurbs_atlas::cli {

namespace {

using nlohmann::json;

template <int D>
std::vector<Eigen::Matrix<double, D, 1>> pointsOf(const json& a) {
    std::vector<Eigen::Matrix<double, D, 1>> out;
    for (const json& p : a) {
        if (!p.is_array() || p.size() != D) throw std::invalid_argument("a point of " + std::to_string(D) + " numbers");
        Eigen::Matrix<double, D, 1> x;
        for (int k = 0; k < D; ++k) x[k] = p[k].get<double>();
        out.push_back(x);
    }
    return out;
}

}  // namespace

Model modelFromJson(const std::string& text) {
    json j;
    try {
        j = json::parse(text);
    } catch (const json::exception& e) {
        throw InvalidInput({Problem{-1, {}, "model", "a model as JSON (Model.to_json)", std::string("not JSON: ") + e.what()}});
    }
    Model m;
    int index = -1;
    std::string field = "patches";
    try {
        m.metresPerUnit = j.value("metres_per_unit", 1.0);
        for (const json& p : j.at("patches")) {
            ++index;
            Patch patch;
            field = "name";
            patch.name = p.value("name", std::string());
            patch.sourceId = p.value("source_id", -1);
            patch.shapeFace = p.value("shape_face", -1);
            patch.reversed = p.value("reversed", false);
            patch.freeEdges = p.value("free_edges", false);
            field = "colour";
            if (p.contains("colour") && !p["colour"].is_null()) {
                patch.hasColour = true;
                for (int k = 0; k < 3; ++k) patch.colour[k] = p["colour"].at(k).get<float>();
            }
            field = "surface";
            NurbsSurface& s = patch.surface;
            s.orderU = p.at("order_u").get<int>();
            s.orderV = p.at("order_v").get<int>();
            s.countU = p.at("count_u").get<int>();
            s.countV = p.at("count_v").get<int>();
            s.knotsU = p.at("knots_u").get<std::vector<double>>();
            s.knotsV = p.at("knots_v").get<std::vector<double>>();
            field = "points";
            s.points = pointsOf<3>(p.at("points"));
            s.weights = p.at("weights").get<std::vector<double>>();
            field = "trims";
            for (const json& l : p.at("trims")) {
                TrimLoop loop;
                loop.outer = l.at("outer").get<bool>();
                for (const json& c : l.at("curves")) {
                    NurbsCurve2 curve;
                    curve.order = c.at("order").get<int>();
                    curve.knots = c.at("knots").get<std::vector<double>>();
                    curve.points = pointsOf<2>(c.at("points"));
                    curve.weights = c.at("weights").get<std::vector<double>>();
                    loop.curves.push_back(std::move(curve));
                }
                patch.trims.push_back(std::move(loop));
            }
            m.patches.push_back(std::move(patch));
        }
        index = -1;
        field = "adjacency";
        if (j.contains("adjacency")) {
            m.topologyKnown = true;
            for (const json& a : j["adjacency"])
                m.addAdjacency(a.at(0).get<int>(), a.at(1).get<int>(), a.size() > 2 ? a.at(2).get<double>() : 0.0);
        }
    } catch (const std::exception& e) {
        throw InvalidInput({Problem{index, index >= 0 && index < static_cast<int>(m.patches.size()) ? m.patches[index].name : "",
                                    field, "the field as Model.to_json writes it", e.what()}});
    }
    return m;
}

}  // namespace nurbs_atlas::cli
