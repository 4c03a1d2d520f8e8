// libFuzzer target: arbitrary patch arrays (orders, counts, knots, points, weights, trims
// decoded from the bytes) through validate() and, when valid, the whole atlas. Invalid
// input must be refused with InvalidInput naming the problem; nothing may crash.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_atlas.h"
#include "nurbs_atlas/atlas.h"

using namespace nurbs_atlas;

namespace {

struct Bytes {
    const uint8_t* p;
    size_t n;
    uint8_t byte() {
        if (!n) return 0;
        --n;
        return *p++;
    }
    /// A double: mostly small numbers, sometimes raw bit patterns (NaN, Inf, huge, tiny).
    double real() {
        const uint8_t kind = byte();
        if (kind < 200) return (static_cast<int>(byte()) - 128) / 16.0;
        uint64_t bits = 0;
        for (int k = 0; k < 8; ++k) bits = (bits << 8) | byte();
        double d;
        std::memcpy(&d, &bits, sizeof d);
        return d;
    }
};

}  // namespace

// The entry point; the regression test compiles this file again under another name.
#ifndef NURBS_ATLAS_FUZZ_ENTRY
#define NURBS_ATLAS_FUZZ_ENTRY LLVMFuzzerTestOneInput
#endif

extern "C" int NURBS_ATLAS_FUZZ_ENTRY(const uint8_t* data, size_t size) {
    Bytes in{data, size};
    Model model;
    const int patches = 1 + in.byte() % 4;
    for (int k = 0; k < patches && in.n > 0; ++k) {
        Patch patch;
        NurbsSurface& s = patch.surface;
        s.orderU = 1 + in.byte() % 5;
        s.orderV = 1 + in.byte() % 5;
        s.countU = in.byte() % 7;
        s.countV = in.byte() % 7;
        const int ku = (in.byte() % 3 == 0) ? in.byte() % 14 : s.countU + s.orderU;
        const int kv = (in.byte() % 3 == 0) ? in.byte() % 14 : s.countV + s.orderV;
        double t = 0.0;
        for (int i = 0; i < ku; ++i) s.knotsU.push_back(t += std::abs(in.real()) * (in.byte() % 2));
        t = 0.0;
        for (int i = 0; i < kv; ++i) s.knotsV.push_back(t += std::abs(in.real()) * (in.byte() % 2));
        const int np = (in.byte() % 5 == 0) ? in.byte() % 40 : s.countU * s.countV;
        for (int i = 0; i < np; ++i) s.points.emplace_back(in.real(), in.real(), in.real());
        if (in.byte() % 2)
            for (int i = 0; i < np; ++i) s.weights.push_back(in.real());
        if (in.byte() % 3 == 0) {
            TrimLoop loop;
            const int curves = 1 + in.byte() % 3;
            for (int c = 0; c < curves; ++c) {
                NurbsCurve2 curve;
                curve.order = 1 + in.byte() % 4;
                const int cp = in.byte() % 6;
                for (int i = 0; i < cp; ++i) curve.points.emplace_back(in.real(), in.real());
                double tc = 0.0;
                for (int i = 0; i < cp + curve.order; ++i) curve.knots.push_back(tc += (in.byte() % 2));
                loop.curves.push_back(std::move(curve));
            }
            patch.trims.push_back(std::move(loop));
        }
        model.patches.push_back(std::move(patch));
    }
    if (validate(model).empty()) {
        fuzz::smallAtlas(model);
    } else {
        try {
            validateOrThrow(model);
        } catch (const InvalidInput&) {
        }
    }
    return 0;
}
