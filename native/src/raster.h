#pragma once
// Internal: an RGB picture for the layout and pattern PNGs — regions filled even-odd by
// scanlines, lines — encoded by libpng.
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "polygon.h"

namespace nurbs_atlas::detail {

using Rgb = std::array<unsigned char, 3>;

/// The colour of chart `chart` (golden-ratio hues), darkened by `shade` (1: as is).
Rgb chartColour(int chart, double shade);

class Image {
public:
    Image(int width, int height);  ///< white
    int width() const { return width_; }
    int height() const { return height_; }
    /// Pixel coordinates with y up (row 0 is the bottom of the picture).
    void fill(const Region2& region, const Rgb& colour);
    void line(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Rgb& colour);
    std::string png() const;

private:
    int width_, height_;
    std::vector<unsigned char> rgb_;
};

}  // namespace nurbs_atlas::detail
