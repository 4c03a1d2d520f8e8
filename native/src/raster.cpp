#include "raster.h"

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <new>
#include <stdexcept>

#include <png.h>

namespace nurbs_atlas::detail {

namespace {

void appendBytes(png_structp png, png_bytep data, png_size_t length) {
    static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), length);
}

}  // namespace

Rgb chartColour(int chart, double shade) {
    const double h = std::fmod(chart * 0.381966, 1.0) * 6.0;
    const double x = 1.0 - std::abs(std::fmod(h, 2.0) - 1.0);
    double r = 0, g = 0, b = 0;
    if (h < 1) r = 1, g = x;
    else if (h < 2) r = x, g = 1;
    else if (h < 3) g = 1, b = x;
    else if (h < 4) g = x, b = 1;
    else if (h < 5) r = x, b = 1;
    else r = 1, b = x;
    return {static_cast<unsigned char>(255 * (0.45 + 0.4 * r) * shade),
            static_cast<unsigned char>(255 * (0.45 + 0.4 * g) * shade),
            static_cast<unsigned char>(255 * (0.45 + 0.4 * b) * shade)};
}

Image::Image(int width, int height)
    : width_(std::max(1, width)), height_(std::max(1, height)),
      rgb_(static_cast<std::size_t>(width_) * height_ * 3, 255) {}

void Image::fill(const Region2& region, const Rgb& colour) {
    const Box2 b = regionBox(region);
    if (b.empty()) return;
    const int y0 = std::max(0, static_cast<int>(b.lo.y())), y1 = std::min(height_ - 1, static_cast<int>(b.hi.y()) + 1);
    std::vector<double> xs;
    for (int y = y0; y <= y1; ++y) {
        xs.clear();
        const double yc = y + 0.5;
        for (const auto& l : region)
            for (std::size_t i = 0, j = l.size() - 1; i < l.size(); j = i++)
                if ((l[i].y() > yc) != (l[j].y() > yc))
                    xs.push_back(l[i].x() + (yc - l[i].y()) / (l[j].y() - l[i].y()) * (l[j].x() - l[i].x()));
        std::sort(xs.begin(), xs.end());
        for (std::size_t k = 0; k + 1 < xs.size(); k += 2)
            for (int x = std::max(0, static_cast<int>(std::ceil(xs[k] - 0.5)));
                 x <= std::min(width_ - 1, static_cast<int>(std::floor(xs[k + 1] - 0.5))); ++x) {
                unsigned char* px = &rgb_[(static_cast<std::size_t>(height_ - 1 - y) * width_ + x) * 3];
                std::copy(colour.begin(), colour.end(), px);
            }
    }
}

void Image::line(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Rgb& colour) {
    const int steps = std::clamp(static_cast<int>((b - a).norm() * 2), 1, 1 << 16);
    for (int k = 0; k <= steps; ++k) {
        const Eigen::Vector2d q = a + (b - a) * (static_cast<double>(k) / steps);
        const int x = static_cast<int>(q.x()), y = static_cast<int>(q.y());
        if (x < 0 || y < 0 || x >= width_ || y >= height_) continue;
        unsigned char* px = &rgb_[(static_cast<std::size_t>(height_ - 1 - y) * width_ + x) * 3];
        std::copy(colour.begin(), colour.end(), px);
    }
}

std::string Image::png() const {
    std::string out;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info) {
        png_destroy_write_struct(&png, &info);
        throw std::bad_alloc();
    }
    if (setjmp(png_jmpbuf(png))) {  // libpng reports its errors by longjmp
        png_destroy_write_struct(&png, &info);
        throw std::runtime_error("PNG encoding failed");
    }
    png_set_write_fn(png, &out, appendBytes, nullptr);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width_), static_cast<png_uint_32>(height_), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < height_; ++y)
        png_write_row(png, const_cast<png_bytep>(&rgb_[static_cast<std::size_t>(y) * width_ * 3]));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return out;
}

}  // namespace nurbs_atlas::detail
