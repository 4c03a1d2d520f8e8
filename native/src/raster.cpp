#include "raster.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace nurbs_atlas::detail {

namespace {

std::uint32_t crc32(const unsigned char* d, std::size_t n, std::uint32_t c = 0xffffffffu) {
    static const auto table = [] {
        std::array<std::uint32_t, 256> t{};
        for (std::uint32_t i = 0; i < 256; ++i) {
            std::uint32_t x = i;
            for (int k = 0; k < 8; ++k) x = (x & 1) ? 0xedb88320u ^ (x >> 1) : x >> 1;
            t[i] = x;
        }
        return t;
    }();
    for (std::size_t i = 0; i < n; ++i) c = table[(c ^ d[i]) & 0xff] ^ (c >> 8);
    return c;
}

void be32(std::string& s, std::uint32_t v) {
    for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

void chunk(std::string& png, const char* type, const std::string& data) {
    be32(png, static_cast<std::uint32_t>(data.size()));
    std::string body(type, 4);
    body += data;
    png += body;
    be32(png, crc32(reinterpret_cast<const unsigned char*>(body.data()), body.size()) ^ 0xffffffffu);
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
    // IHDR, one IDAT of stored (uncompressed) deflate blocks, IEND.
    std::string raw;
    raw.reserve(static_cast<std::size_t>(height_) * (3 * width_ + 1));
    for (int y = 0; y < height_; ++y) {
        raw.push_back(0);  // filter: none
        raw.append(reinterpret_cast<const char*>(&rgb_[static_cast<std::size_t>(y) * width_ * 3]),
                   static_cast<std::size_t>(width_) * 3);
    }
    std::string z;
    z.push_back(0x78);
    z.push_back(0x01);
    std::uint32_t a1 = 1, a2 = 0;
    for (unsigned char c : raw) {
        a1 = (a1 + c) % 65521;
        a2 = (a2 + a1) % 65521;
    }
    for (std::size_t pos = 0;;) {
        const std::size_t len = std::min<std::size_t>(65535, raw.size() - pos);
        const bool last = pos + len >= raw.size();
        z.push_back(last ? 1 : 0);
        z.push_back(static_cast<char>(len & 0xff));
        z.push_back(static_cast<char>(len >> 8));
        z.push_back(static_cast<char>(~len & 0xff));
        z.push_back(static_cast<char>((~len >> 8) & 0xff));
        z.append(raw, pos, len);
        pos += len;
        if (last) break;
    }
    be32(z, (a2 << 16) | a1);
    std::string png = "\x89PNG\r\n\x1a\n";
    std::string ihdr;
    be32(ihdr, static_cast<std::uint32_t>(width_));
    be32(ihdr, static_cast<std::uint32_t>(height_));
    ihdr += std::string("\x08\x02\x00\x00\x00", 5);
    chunk(png, "IHDR", ihdr);
    chunk(png, "IDAT", z);
    chunk(png, "IEND", "");
    return png;
}

}  // namespace nurbs_atlas::detail
