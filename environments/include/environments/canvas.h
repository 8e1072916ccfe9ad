// A small RGB raster for drawing video frames: filled shapes with anti-aliased edges and a
// built-in 5x7 bitmap font. The project's own drawing code, no external art.
#ifndef ENVIRONMENTS_CANVAS_H_
#define ENVIRONMENTS_CANVAS_H_

#include <cstdint>
#include <string_view>
#include <vector>

namespace scalestudy::environments {

struct Color {
  std::uint8_t r = 0, g = 0, b = 0;
};

// Pixel (0, 0) is the top-left; coordinates are in pixels (doubles, for sub-pixel placement).
class Canvas {
 public:
  Canvas(int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }
  // width x height x 3 bytes, row-major RGB (ffmpeg's rgb24).
  const std::vector<std::uint8_t>& pixels() const { return pixels_; }
  Color At(int x, int y) const;

  void Fill(Color c);
  void FillRect(double x0, double y0, double x1, double y1, Color c);
  // A rectangle of size (length x width) centred at (cx, cy), rotated by `angle` radians
  // (counter-clockwise on screen).
  void FillRotatedRect(double cx, double cy, double length, double width, double angle, Color c);
  void FillCircle(double cx, double cy, double radius, Color c);
  void StrokeCircle(double cx, double cy, double radius, double thickness, Color c);
  void Line(double x0, double y0, double x1, double y1, double thickness, Color c);
  // Upper-case letters, digits, space and . , : - / ( ) % + = ! ? ^; `scale` pixels per font dot.
  void Text(double x, double y, std::string_view text, int scale, Color c);
  static int TextWidth(std::string_view text, int scale) {
    return static_cast<int>(text.size()) * 6 * scale;
  }

 private:
  // Blends c into pixel (x, y) with coverage in [0, 1].
  void Blend(int x, int y, Color c, double coverage);
  // Fills the pixels whose centres have signed distance < 0 (edge anti-aliased over a pixel).
  template <typename SignedDistance>
  void FillShape(double x0, double y0, double x1, double y1, SignedDistance distance, Color c);

  int width_, height_;
  std::vector<std::uint8_t> pixels_;
};

}  // namespace scalestudy::environments

#endif  // ENVIRONMENTS_CANVAS_H_
