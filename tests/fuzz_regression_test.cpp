// Every input the fuzzers ever found a crash, hang or sanitizer finding with
// (tests/fuzz/regressions/<target>/) runs through the fuzz entry points again here, on
// every build: each must end in a model or a clear InvalidInput.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>

#define NURBS_ATLAS_FUZZ_ENTRY fuzzModelEntry
#include "fuzz/fuzz_model.cpp"
#undef NURBS_ATLAS_FUZZ_ENTRY
#define NURBS_ATLAS_FUZZ_ENTRY fuzzBptEntry
#include "fuzz/fuzz_bpt.cpp"
#undef NURBS_ATLAS_FUZZ_ENTRY

namespace {

template <class Entry>
int runAll(const std::string& target, Entry entry) {
    const auto dir = std::filesystem::path(NURBS_ATLAS_SOURCE_DIR) / "tests" / "fuzz" / "regressions" / target;
    int n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        std::ifstream f(e.path(), std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(f)), {});
        INFO(e.path().string());
        CHECK(entry(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()) == 0);
        ++n;
    }
    return n;
}

}  // namespace

TEST_CASE("fuzzer findings stay fixed: arbitrary patch arrays", "[fuzz]") {
    CHECK(runAll("model", fuzzModelEntry) >= 1);
}

TEST_CASE("fuzzer findings stay fixed: .bpt text", "[fuzz]") {
    runAll("bpt", fuzzBptEntry);
}
