#pragma once
/// \file contain.h
/// Running a job whose library code may crash (Open CASCADE's readers on a damaged file) in
/// a forked child process, so that a fault, a hang or a runaway allocation ends as a clear
/// error naming the file and the stage, never as a signal of the calling process.
#include <functional>
#include <string>

namespace nurbs_atlas::cli {

struct ContainLimits {
    double seconds = 900.0;        ///< wall time the child may take (0: no limit)
    double memoryBytes = 0.0;      ///< address space the child may allocate (0: no limit)
};

/// Forks; the child runs `job` and exits with its return value (stdout and stderr are
/// shared). Returns the child's exit code, or 1 after printing to stderr what ended it:
/// "nurbs-atlas: FILE: crashed (SIGSEGV, Segmentation fault) while reading it with Open CASCADE;
/// the file is probably damaged", or "FILE: timed out after N s while STAGE".
/// `file` names the input in those messages.
int runContained(const std::string& file, const ContainLimits& limits, const std::function<int()>& job);

/// In the child of runContained: what it is doing now (shown if it dies there). Elsewhere: nothing.
void containedStage(const std::string& stage);

}  // namespace nurbs_atlas::cli
