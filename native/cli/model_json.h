#pragma once
/// \file model_json.h
/// Reading back the JSON that modelToJson() writes (the add-on keeps models in that form).
#include <string>

#include "nurbs_atlas/model.h"

namespace nurbs_atlas::cli {

/// The model of modelToJson()'s text. Throws InvalidInput naming the patch and the field
/// when the text is not such a model.
Model modelFromJson(const std::string& text);

}  // namespace nurbs_atlas::cli
