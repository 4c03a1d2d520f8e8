#pragma once
/// \file serve.h
/// `nurbs-atlas serve`: the command line kept running for a host (the Blender add-on) that
/// reads many CAD files. Loading Open CASCADE's libraries (symbol binding of some seventy
/// shared objects) costs a new process more than reading a small file; a server pays it
/// once, and runs each request in a fork of itself, or a job that forks for its risky part
/// itself (runContained) as it is, so a file that crashes Open CASCADE ends only a child.
///
/// Protocol on stdin/stdout, one request at a time: a request is one line, the command's
/// arguments separated by tabs (no tab or newline inside an argument); the answer is a line
/// "CODE SIGNAL LENGTH" (the job's exit code, the signal that ended it or 0, the length of
/// what it printed on stderr) followed by those LENGTH bytes. The job's stdout is discarded.
/// The server ends when its stdin closes.
#include <functional>
#include <string>
#include <vector>

namespace nurbs_atlas::cli {

/// Serves requests until stdin closes; `run(arguments)` runs one and returns its exit code:
/// in a fork, or, where `containsItself(arguments)` (a job that forks for its risky part,
/// runContained), in the server with its stdout discarded and its stderr kept. Returns 0.
int serve(const std::function<int(const std::vector<std::string>&)>& run,
          const std::function<bool(const std::vector<std::string>&)>& containsItself);

}  // namespace nurbs_atlas::cli
