#pragma once
// What both fuzz targets do with a model that got through: a small atlas (4 cells per
// patch, one thread). InvalidInput is an answer; a crash, a hang or any other exception
// is a finding.
#include "nurbs_atlas/atlas.h"

namespace nurbs_atlas::fuzz {

inline void smallAtlas(const Model& model) {
    try {
        AtlasOptions o;
        o.flatten.gridCells = 4;
        RunContext one(1);
        buildAtlas(model, o, &one);
    } catch (const InvalidInput&) {
    }
}

}  // namespace nurbs_atlas::fuzz
