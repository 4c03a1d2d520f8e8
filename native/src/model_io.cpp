#include "nurbs_atlas/model_io.h"

#include "nurbs_atlas/json.h"

namespace nurbs_atlas {

namespace {

template <class Pts>
void writePoints(JsonWriter& w, const Pts& pts) {
    w.beginArray();
    for (const auto& p : pts) {
        w.beginArray();
        for (int k = 0; k < p.size(); ++k) w.value(p[k]);
        w.endArray();
    }
    w.endArray();
}

}  // namespace

std::string modelToJson(const Model& model) {
    JsonWriter w;
    w.beginObject().field("format", "nurbs-atlas-model/1").field("metres_per_unit", model.metresPerUnit);
    w.key("patches").beginArray();
    for (const Patch& p : model.patches) {
        const NurbsSurface& s = p.surface;
        w.beginObject().field("name", p.name).field("source_id", p.sourceId).field("reversed", p.reversed);
        if (p.shapeFace >= 0) w.field("shape_face", p.shapeFace);
        if (model.topologyKnown) w.field("free_edges", p.freeEdges);
        if (p.hasColour) {
            w.key("colour").beginArray();
            for (int k = 0; k < 3; ++k) w.value(static_cast<double>(p.colour[k]));
            w.endArray();
        }
        w.field("order_u", s.orderU).field("order_v", s.orderV).field("count_u", s.countU).field("count_v", s.countV);
        w.key("knots_u").array(s.knotsU).key("knots_v").array(s.knotsV);
        w.key("points");
        writePoints(w, s.points);
        w.key("weights").array(s.weights);
        w.key("trims").beginArray();
        for (const TrimLoop& loop : p.trims) {
            w.beginObject().field("outer", loop.outer).key("curves").beginArray();
            for (const NurbsCurve2& c : loop.curves) {
                w.beginObject().field("order", c.order).key("knots").array(c.knots).key("points");
                writePoints(w, c.points);
                w.key("weights").array(c.weights).endObject();
            }
            w.endArray().endObject();
        }
        w.endArray().endObject();
    }
    w.endArray();
    if (model.topologyKnown) {
        w.key("adjacency").beginArray();
        for (const auto& [a, b] : model.adjacency)
            w.beginArray().value(a).value(b).value(model.adjacencyToleranceOf(a, b)).endArray();
        w.endArray();
    }
    w.endObject();
    return w.str();
}

std::string problemsToJson(const std::vector<Problem>& problems) {
    JsonWriter w;
    w.beginObject().field("valid", problems.empty()).key("problems").beginArray();
    for (const Problem& p : problems)
        w.beginObject()
            .field("patch", p.patch)
            .field("patch_name", p.patchName)
            .field("field", p.field)
            .field("expected", p.expected)
            .field("found", p.found)
            .field("message", p.message())
            .endObject();
    w.endArray().endObject();
    return w.str();
}

}  // namespace nurbs_atlas
