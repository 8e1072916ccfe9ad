#include "environments/canvas.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>

namespace scalestudy::environments {
namespace {

// 5x7 glyphs, one byte per row, bit 4 = leftmost column.
struct Glyph {
  char c;
  std::array<std::uint8_t, 7> rows;
};

constexpr Glyph kFont[] = {
    {'A', {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
    {'B', {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E}},
    {'C', {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}},
    {'D', {0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E}},
    {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}},
    {'F', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10}},
    {'G', {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}},
    {'H', {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
    {'I', {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
    {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}},
    {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}},
    {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}},
    {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
    {'O', {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}},
    {'P', {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10}},
    {'Q', {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}},
    {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}},
    {'S', {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}},
    {'T', {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}},
    {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04}},
    {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}},
    {'X', {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11}},
    {'Y', {0x11, 0x11, 0x0A, 0x04, 0x04, 0x04, 0x04}},
    {'Z', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}},
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}},
    {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}},
    {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}},
    {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}},
    {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}},
    {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}},
    {',', {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}},
    {':', {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00}},
    {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
    {'/', {0x01, 0x01, 0x02, 0x04, 0x08, 0x10, 0x10}},
    {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}},
    {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}},
    {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}},
    {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}},
    {'=', {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}},
    {'!', {0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04}},
    {'^', {0x04, 0x0E, 0x15, 0x04, 0x04, 0x04, 0x04}},
    {'?', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04}},
};

const Glyph* FindGlyph(char c) {
  const char upper = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (const Glyph& g : kFont) {
    if (g.c == upper) return &g;
  }
  return nullptr;
}

}  // namespace

Canvas::Canvas(int width, int height)
    : width_(width), height_(height), pixels_(static_cast<size_t>(width) * height * 3, 0) {}

Color Canvas::At(int x, int y) const {
  const size_t i = (static_cast<size_t>(y) * width_ + x) * 3;
  return {pixels_[i], pixels_[i + 1], pixels_[i + 2]};
}

void Canvas::Fill(Color c) {
  for (size_t i = 0; i < pixels_.size(); i += 3) {
    pixels_[i] = c.r;
    pixels_[i + 1] = c.g;
    pixels_[i + 2] = c.b;
  }
}

void Canvas::Blend(int x, int y, Color c, double coverage) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_ || coverage <= 0.0) return;
  std::uint8_t* p = pixels_.data() + (static_cast<size_t>(y) * width_ + x) * 3;
  if (coverage >= 1.0) {  // inside the shape, most pixels: the colour itself, no rounding
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
    return;
  }
  const double a = coverage;
  p[0] = static_cast<std::uint8_t>(std::lround(p[0] + a * (c.r - p[0])));
  p[1] = static_cast<std::uint8_t>(std::lround(p[1] + a * (c.g - p[1])));
  p[2] = static_cast<std::uint8_t>(std::lround(p[2] + a * (c.b - p[2])));
}

template <typename SignedDistance>
void Canvas::FillShape(double x0, double y0, double x1, double y1, SignedDistance distance,
                       Color c) {
  const int ix0 = std::max(0, static_cast<int>(std::floor(x0)) - 1);
  const int iy0 = std::max(0, static_cast<int>(std::floor(y0)) - 1);
  const int ix1 = std::min(width_ - 1, static_cast<int>(std::ceil(x1)) + 1);
  const int iy1 = std::min(height_ - 1, static_cast<int>(std::ceil(y1)) + 1);
  for (int y = iy0; y <= iy1; ++y) {
    for (int x = ix0; x <= ix1; ++x) {
      Blend(x, y, c, 0.5 - distance(x + 0.5, y + 0.5));
    }
  }
}

void Canvas::FillRect(double x0, double y0, double x1, double y1, Color c) {
  FillShape(
      x0, y0, x1, y1,
      [&](double x, double y) {
        return std::max(std::max(x0 - x, x - x1), std::max(y0 - y, y - y1));
      },
      c);
}

void Canvas::FillRotatedRect(double cx, double cy, double length, double width, double angle,
                             Color c) {
  const double ca = std::cos(angle), sa = std::sin(angle);
  const double reach = 0.5 * std::hypot(length, width);
  FillShape(
      cx - reach, cy - reach, cx + reach, cy + reach,
      [&](double x, double y) {
        const double dx = x - cx, dy = y - cy;
        const double along = dx * ca - dy * sa;  // screen y points down: rotate counter-clockwise
        const double across = dx * sa + dy * ca;
        return std::max(std::abs(along) - length / 2, std::abs(across) - width / 2);
      },
      c);
}

void Canvas::FillCircle(double cx, double cy, double radius, Color c) {
  FillShape(
      cx - radius, cy - radius, cx + radius, cy + radius,
      [&](double x, double y) { return std::hypot(x - cx, y - cy) - radius; }, c);
}

void Canvas::StrokeCircle(double cx, double cy, double radius, double thickness, Color c) {
  const double outer = radius + thickness / 2;
  FillShape(
      cx - outer, cy - outer, cx + outer, cy + outer,
      [&](double x, double y) {
        return std::abs(std::hypot(x - cx, y - cy) - radius) - thickness / 2;
      },
      c);
}

void Canvas::Line(double x0, double y0, double x1, double y1, double thickness, Color c) {
  const double dx = x1 - x0, dy = y1 - y0;
  const double length2 = std::max(1e-12, dx * dx + dy * dy);
  const double pad = thickness;
  FillShape(
      std::min(x0, x1) - pad, std::min(y0, y1) - pad, std::max(x0, x1) + pad,
      std::max(y0, y1) + pad,
      [&](double x, double y) {
        const double t = std::clamp(((x - x0) * dx + (y - y0) * dy) / length2, 0.0, 1.0);
        return std::hypot(x - (x0 + t * dx), y - (y0 + t * dy)) - thickness / 2;
      },
      c);
}

void Canvas::Text(double x, double y, std::string_view text, int scale, Color c) {
  for (size_t i = 0; i < text.size(); ++i) {
    const Glyph* g = FindGlyph(text[i]);
    if (g == nullptr) continue;
    const double gx = x + static_cast<double>(i) * 6 * scale;
    for (int row = 0; row < 7; ++row) {
      for (int col = 0; col < 5; ++col) {
        if (g->rows[row] & (0x10 >> col)) {
          FillRect(gx + col * scale, y + row * scale, gx + (col + 1) * scale, y + (row + 1) * scale,
                   c);
        }
      }
    }
  }
}

}  // namespace scalestudy::environments
