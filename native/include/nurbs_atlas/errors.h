#pragma once
/// \file errors.h
/// The two kinds of failure (ARCHITECTURE.md §3): a caller's mistake is an
/// InvalidInput listing every Problem found; a numerical shortfall is data in a
/// result and never thrown.

#include <stdexcept>
#include <string>
#include <vector>

namespace nurbs_atlas {

/// One thing wrong with the input: which patch, which field, what was expected,
/// what was found. `patch` is the index in the model (-1 outside a model).
struct Problem {
    int patch = -1;
    std::string patchName;
    std::string field;     ///< dotted path, e.g. "surface.knotsU" or "trims[0].curves[1].weights[3]"
    std::string expected;
    std::string found;

    /// "patch 3 'Hood': surface.knotsU: expected 10 knots (count 6 + order 4), found 9"
    std::string message() const;
};

/// Thrown for a caller's mistake; what() joins every problem's message, one a line.
class InvalidInput : public std::invalid_argument {
public:
    explicit InvalidInput(std::vector<Problem> problems);
    const std::vector<Problem>& problems() const { return problems_; }

private:
    std::vector<Problem> problems_;
};

/// Thrown when a RunContext reports cancellation (the caller asked for it).
class Cancelled : public std::runtime_error {
public:
    Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace nurbs_atlas
