#pragma once
/// \file options.h
/// The atlas options every route (the command line, the Python binding, the add-on) passes
/// to buildAtlas, checked once here: their names as the binding and the add-on spell them,
/// their ranges, and one parser per named choice.
#include <string>
#include <vector>

#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/errors.h"

namespace nurbs_atlas {

/// One numeric option and the values it takes (inclusive).
struct OptionRange {
    const char* name;  ///< as the binding and the add-on spell it ("texture_size"; the CLI "--texture-size")
    double lo, hi;
    bool whole;        ///< a whole number
    const char* meaning;
};

/// threshold, grid_cells, texture_width, texture_height, texture_size (both at once: a
/// square), margin, tiles.
const std::vector<OptionRange>& atlasOptionRanges();
/// The range of `name`; std::out_of_range for a name not in the table.
const OptionRange& atlasOptionRange(const std::string& name);

/// Every option of `o` outside its range, one Problem each (field = its name), or none.
std::vector<Problem> checkOptions(const AtlasOptions& o);
/// InvalidInput with every problem checkOptions finds.
void checkOptionsOrThrow(const AtlasOptions& o);

/// "none", "weak", "strong" (any case); InvalidInput naming the field otherwise.
Strictness parseStrictness(const std::string& s);
/// "horizon", "boxes", "free" (any case).
PackMethod parsePackMethod(const std::string& s);
/// "newton", "paper" (any case).
FlattenSolver parseSolver(const std::string& s);

}  // namespace nurbs_atlas
