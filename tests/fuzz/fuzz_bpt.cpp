// libFuzzer target: the .bpt reader, then — for what parses — validation and the atlas.
// Any input must end in a model or in InvalidInput; a crash, a hang or another
// exception is a finding. Build and run: scripts/fuzz.sh.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_atlas.h"
#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/io_bpt.h"

using namespace nurbs_atlas;

// The entry point; the regression test compiles this file again under another name.
#ifndef NURBS_ATLAS_FUZZ_ENTRY
#define NURBS_ATLAS_FUZZ_ENTRY LLVMFuzzerTestOneInput
#endif

extern "C" int NURBS_ATLAS_FUZZ_ENTRY(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    Model model;
    try {
        model = parseBpt(text, "fuzz");
    } catch (const InvalidInput&) {
        return 0;
    }
    if (model.patches.size() > 8) return 0;  // keep each run short: the atlas of a few patches
    fuzz::smallAtlas(model);
    return 0;
}
