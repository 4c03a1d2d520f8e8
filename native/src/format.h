#pragma once
// Internal: how numbers appear in Problem messages.
#include <sstream>
#include <string>

namespace nurbs_atlas::detail {

/// A number with up to 10 significant digits, as in "found 0.2" or "found 1e-13".
inline std::string num(double x) {
    std::ostringstream s;
    s.precision(10);
    s << x;
    return s.str();
}

}  // namespace nurbs_atlas::detail
