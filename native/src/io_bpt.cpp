#include "nurbs_atlas/io_bpt.h"

#include <cmath>
#include <fstream>
#include <sstream>

namespace nurbs_atlas {

namespace {

struct Lines {
    std::istringstream in;
    int number = 0;
    std::string name;

    [[noreturn]] void fail(const std::string& expected, const std::string& found) const {
        throw InvalidInput({Problem{-1, name, "line " + std::to_string(number), expected, found}});
    }
    /// The next non-blank line split into numbers; `want` of them.
    std::vector<double> numbers(std::size_t want, const std::string& what) {
        std::string line;
        while (std::getline(in, line)) {
            ++number;
            if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
            std::istringstream ls(line);
            std::vector<double> v;
            std::string tok;
            while (ls >> tok) {
                char* end = nullptr;
                const double x = std::strtod(tok.c_str(), &end);
                if (end == tok.c_str() || *end != '\0' || !std::isfinite(x)) fail(what, "'" + line + "'");
                v.push_back(x);
            }
            if (v.size() != want) fail(what, "'" + line + "'");
            return v;
        }
        ++number;
        fail(what, "end of file");
    }
};

}  // namespace

Model parseBpt(const std::string& text, const std::string& name) {
    Lines lines{std::istringstream(text), 0, name};
    const double count = lines.numbers(1, "the number of patches")[0];
    if (count < 1 || count != std::floor(count) || count > 1e6) lines.fail("a patch count from 1 to 1e6", std::to_string(count));
    Model model;
    for (int p = 0; p < static_cast<int>(count); ++p) {
        const auto deg = lines.numbers(2, "patch " + std::to_string(p) + ": two degrees \"m n\"");
        if (deg[0] < 1 || deg[1] < 1 || deg[0] >= kMaxOrder || deg[1] >= kMaxOrder || deg[0] != std::floor(deg[0]) ||
            deg[1] != std::floor(deg[1]))
            lines.fail("degrees from 1 to " + std::to_string(kMaxOrder - 1), std::to_string(deg[0]) + " " + std::to_string(deg[1]));
        const int m = static_cast<int>(deg[0]), n = static_cast<int>(deg[1]);
        Patch patch;
        NurbsSurface& s = patch.surface;
        s.orderU = m + 1;
        s.orderV = n + 1;
        s.countU = m + 1;
        s.countV = n + 1;
        s.knotsU.assign(s.orderU, 0.0);
        s.knotsU.resize(2 * s.orderU, 1.0);
        s.knotsV.assign(s.orderV, 0.0);
        s.knotsV.resize(2 * s.orderV, 1.0);
        s.points.resize(static_cast<std::size_t>(s.countU) * s.countV);
        for (int i = 0; i <= m; ++i)
            for (int j = 0; j <= n; ++j) {
                const auto xyz = lines.numbers(3, "patch " + std::to_string(p) + ": a point \"x y z\"");
                s.points[j * s.countU + i] = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
            }
        patch.name = name + " " + std::to_string(p);
        patch.sourceId = p;
        model.patches.push_back(std::move(patch));
    }
    return model;
}

Model readBpt(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw InvalidInput({Problem{-1, path, "file", "a readable .bpt file", "cannot open it"}});
    std::stringstream ss;
    ss << f.rdbuf();
    std::string stem = path.substr(path.find_last_of('/') + 1);
    stem = stem.substr(0, stem.find_last_of('.'));
    return parseBpt(ss.str(), stem);
}

}  // namespace nurbs_atlas
