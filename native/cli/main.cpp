// nurbs-atlas: the command line of NURBS Atlas.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "nurbs_atlas/model_io.h"
#include "nurbs_atlas/shapes.h"
#include "nurbs_atlas/tessellate.h"

namespace fs = std::filesystem;
using namespace nurbs_atlas;

namespace {

const char* kUsage =
    "usage: nurbs-atlas COMMAND [options]\n"
    "\n"
    "commands:\n"
    "  demo --out DIR [--resolution N]   run on the embedded demo model; writes model.json,\n"
    "                                    validation.json and tessellation.obj into DIR\n"
    "  help                              this text\n"
    "\n"
    "options:\n"
    "  --out DIR         output folder (created if missing)\n"
    "  --resolution N    tessellation samples per knot span (default 8)\n";

struct Args {
    std::string command;
    std::vector<std::string> positional;
    std::map<std::string, std::string> options;
};

Args parse(int argc, char** argv) {
    Args a;
    for (int i = 1; i < argc; ++i) {
        std::string s = argv[i];
        if (s.rfind("--", 0) == 0) {
            std::string value;
            if (i + 1 < argc && std::strncmp(argv[i + 1], "--", 2) != 0) value = argv[++i];
            a.options[s.substr(2)] = value;
        } else if (a.command.empty()) {
            a.command = s;
        } else {
            a.positional.push_back(s);
        }
    }
    return a;
}

int intOption(const Args& a, const std::string& name, int fallback, int lo, int hi) {
    auto it = a.options.find(name);
    if (it == a.options.end()) return fallback;
    try {
        std::size_t used = 0;
        const int v = std::stoi(it->second, &used);
        if (used != it->second.size() || v < lo || v > hi) throw std::out_of_range("range");
        return v;
    } catch (const std::exception&) {
        throw std::invalid_argument("--" + name + ": expected a whole number from " + std::to_string(lo) +
                                    " to " + std::to_string(hi) + ", found '" + it->second + "'");
    }
}

void writeFile(const fs::path& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + path.string());
}

int runDemo(const Args& a) {
    auto out = a.options.count("out") ? fs::path(a.options.at("out")) : fs::path("out/demo");
    const int resolution = intOption(a, "resolution", 8, 1, 256);
    fs::create_directories(out);
    const Model model = demoModel();
    const auto problems = validate(model);
    writeFile(out / "model.json", modelToJson(model));
    writeFile(out / "validation.json", problemsToJson(problems));
    const Tessellation t = tessellateGrid(model, resolution);
    writeFile(out / "tessellation.obj", toObj(t, model));
    std::cout << "demo model: " << model.patches.size() << " patches, "
              << (problems.empty() ? "valid" : std::to_string(problems.size()) + " problems") << "\n"
              << "  " << (out / "model.json").string() << "        the model (NURBS, trims)\n"
              << "  " << (out / "validation.json").string() << "   its validation report\n"
              << "  " << (out / "tessellation.obj").string() << "  tessellation, " << t.triangles.size()
              << " triangles, vt = (u,v)\n";
    for (const auto& p : problems) std::cerr << p.message() << "\n";
    return problems.empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
    const Args args = parse(argc, argv);
    try {
        if (args.command == "demo") return runDemo(args);
        if (args.command.empty() || args.command == "help" || args.options.count("help")) {
            std::cout << kUsage;
            return args.command.empty() ? 2 : 0;
        }
        std::cerr << "nurbs-atlas: unknown command '" << args.command << "'\n" << kUsage;
        return 2;
    } catch (const InvalidInput& e) {
        std::cerr << "nurbs-atlas: invalid input:\n" << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "nurbs-atlas: " << e.what() << "\n";
        return 1;
    }
}
