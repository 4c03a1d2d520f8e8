#pragma once
/// \file model_io.h
/// Model dumps and validation reports as JSON.

#include <string>

#include "nurbs_atlas/model.h"

namespace nurbs_atlas {

/// The whole model: per patch its name, source id, orders, counts, knots,
/// control points, weights and trim loops.
std::string modelToJson(const Model& model);

/// {"valid": bool, "problems": [{"patch", "patch_name", "field", "expected", "found", "message"}]}
std::string problemsToJson(const std::vector<Problem>& problems);

}  // namespace nurbs_atlas
