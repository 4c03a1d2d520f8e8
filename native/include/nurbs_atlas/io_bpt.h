#pragma once
/// \file io_bpt.h
/// The Bezier patch text format of the Newell teaset: the number of patches,
/// then per patch "m n" (degrees in u and v) and (m+1)(n+1) lines "x y z",
/// u running slowest (point (i, j) is line i*(n+1) + j).

#include <string>

#include "nurbs_atlas/model.h"

namespace nurbs_atlas {

/// Parses .bpt text; `name` prefixes the patch names ("teapot 3"). Bad text
/// throws InvalidInput naming the line, what was expected and what was found.
Model parseBpt(const std::string& text, const std::string& name = "bpt");

/// Reads a .bpt file (InvalidInput when it cannot be opened or parsed).
Model readBpt(const std::string& path);

}  // namespace nurbs_atlas
