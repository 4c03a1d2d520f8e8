#pragma once
/// \file pattern.h
/// A sewing pattern of an atlas: every chart as a flat piece at true physical size
/// (model units × metresPerUnit → mm), laid out as packed. Cut lines solid, patch
/// borders inside a piece dashed, and on both sides of every cut seam the same label
/// and the same notches, so that the pieces can be sewn back together; a legend and
/// a 100 mm scale bar. Also a PNG picture of the atlas layout.
#include <string>
#include <vector>

#include "nurbs_atlas/atlas.h"

namespace nurbs_atlas {

struct PatternOptions {
    std::string title = "NURBS Atlas sewing pattern";
    double notchLength = 4.0;   ///< mm
    double marginMm = 10.0;     ///< around the drawing
};

/// The pattern from the parts of an atlas (so that a stored atlas can be drawn again):
/// the model, its seam graph, each seam's state, the final texture NURBS, each patch's
/// chart and the atlas scale (atlas units per model unit).
std::string sewingPatternSvg(const Model& model, const SeamGraph& seams, const std::vector<SeamState>& states,
                             const std::vector<TextureSurface>& textures, const std::vector<int>& patchChart,
                             double atlasScale, const PatternOptions& options = {});

std::string sewingPatternSvg(const Model& model, const AtlasResult& atlas, const PatternOptions& options = {});

/// The atlas layout as an RGB PNG of size × size pixels: each chart in its colour,
/// patch borders darker (uncompressed deflate: no zlib needed).
std::string layoutPng(const AtlasResult& atlas, int size = 1024);

/// The same from the parts of a stored atlas: each patch's boundary, final texture and chart.
std::string layoutPng(const std::vector<PatchBoundary>& boundaries, const std::vector<TextureSurface>& textures,
                      const std::vector<int>& patchChart, int size = 1024);

}  // namespace nurbs_atlas
