#include "analysis/bar_chart_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace scalestudy::analysis {
namespace {

// Condition colours (colour-blind-safe palette), one per bar within its group.
constexpr const char* kColours[] = {"#0072B2", "#E69F00", "#009E73", "#CC79A7",
                                    "#56B4E9", "#D55E00", "#F0E442", "#999999"};

std::string Number(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.4g", v);
  return text;
}

// A tick step of 1, 2 or 5 times a power of ten giving about five ticks over `span`.
double TickStep(double span) {
  const double raw = span / 5.0;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * power >= raw) return m * power;
  return 10.0 * power;
}

// A generous estimate of a 12 px sans-serif label's length: 7 px per character (UTF-8 continuation
// bytes not counted).
double LabelLength(const std::string& label) {
  size_t characters = 0;
  for (unsigned char c : label)
    if ((c & 0xC0) != 0x80) ++characters;
  return 7.0 * static_cast<double>(characters);
}

constexpr double kCos30 = 0.8660254037844386, kSin30 = 0.5;

}  // namespace

std::string XmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {

constexpr double kWidth = 520, kHeight = 340, kLeft = 70, kRight = 20, kTop = 40, kBottom = 90,
                 kBar = 46, kGap = 14, kGroupGap = 34;
constexpr double kPlotHeight = kHeight - kTop - kBottom;

// The value axis: from `low` to `high` (round numbers around the bars and their error bars, or
// the chart's own), ticks every `tick`.
struct ValueAxis {
  double low = 0.0, high = 0.0, tick = 1.0;
  double Y(double v) const { return kTop + (high - v) / (high - low) * kPlotHeight; }
};

ValueAxis AxisOf(const BarChart& chart) {
  double low = 0.0, high = 0.0;
  for (const Bar& b : chart.bars) {
    if (!std::isfinite(b.value)) continue;
    const double e = std::isfinite(b.error) ? b.error : 0.0;
    low = std::min(low, b.value - e);
    high = std::max(high, b.value + e);
  }
  if (high == low) high = low + 1.0;
  const double step = TickStep(high - low);
  ValueAxis axis;
  axis.low = chart.min.value_or(std::floor(low / step) * step);
  axis.high = chart.max.value_or(std::ceil(high / step) * step);
  axis.tick = TickStep(axis.high - axis.low);
  return axis;
}

// Bar positions: groups separated by a wider gap, the whole row centred in the plot.
std::vector<double> BarPositions(const BarChart& chart) {
  std::vector<double> xs;
  double x = 0.0;
  for (size_t i = 0; i < chart.bars.size(); ++i) {
    if (i > 0) x += chart.bars[i].group != chart.bars[i - 1].group ? kGroupGap : kGap;
    xs.push_back(x);
    x += kBar;
  }
  const double offset = kLeft + std::max(0.0, (kWidth - kLeft - kRight - x) / 2.0);
  for (double& bx : xs) bx += offset;
  return xs;
}

// The value axis, its ticks and grid lines, and its label.
void WriteValueAxis(std::ostream& svg, const BarChart& chart, const ValueAxis& axis) {
  const double tick = axis.tick;
  for (double v = std::ceil(axis.low / tick - 1e-9) * tick; v <= axis.high + 1e-9 * tick;
       v += tick) {
    const double ty = axis.Y(v);
    svg << "<line x1=\"" << kLeft << "\" y1=\"" << ty << "\" x2=\"" << kWidth - kRight << "\" y2=\""
        << ty << "\" stroke=\"#e4e4e4\"/>"
        << "<text x=\"" << kLeft - 6 << "\" y=\"" << ty + 4 << "\" text-anchor=\"end\">"
        << Number(std::fabs(v) < 1e-12 * tick ? 0.0 : v) << "</text>\n";
  }
  svg << "<line x1=\"" << kLeft << "\" y1=\"" << kTop << "\" x2=\"" << kLeft << "\" y2=\""
      << kTop + kPlotHeight << "\" stroke=\"#333\"/>\n"
      << "<text transform=\"translate(16," << kTop + kPlotHeight / 2
      << ") rotate(-90)\" text-anchor=\"middle\">" << XmlEscape(chart.value_label) << "</text>\n";
}

// Bar `b` at `bx` from the zero line `zero`, its error bar, and its label under it, turned so
// long labels fit.
void WriteBar(std::ostream& svg, const Bar& b, double bx, double zero, const ValueAxis& axis,
              int colour) {
  const double cx = bx + kBar / 2;
  if (std::isfinite(b.value)) {
    const double top = std::min(zero, axis.Y(b.value)), bottom = std::max(zero, axis.Y(b.value));
    svg << "<rect class=\"bar\" x=\"" << bx << "\" y=\"" << top << "\" width=\"" << kBar
        << "\" height=\"" << std::max(bottom - top, 0.5) << "\" fill=\"" << kColours[colour % 8]
        << "\"><title>" << XmlEscape(b.label) << ": " << Number(b.value);
    if (std::isfinite(b.error) && b.error > 0) svg << " &#177; " << Number(b.error);
    svg << "</title></rect>\n";
    if (std::isfinite(b.error) && b.error > 0) {
      const double e1 = axis.Y(b.value + b.error), e2 = axis.Y(b.value - b.error);
      svg << "<path class=\"error-bar\" d=\"M" << cx << " " << e1 << "V" << e2 << "M" << cx - 8
          << " " << e1 << "H" << cx + 8 << "M" << cx - 8 << " " << e2 << "H" << cx + 8
          << "\" stroke=\"#222\" stroke-width=\"1.5\" fill=\"none\"/>\n";
    }
  } else {
    svg << "<text x=\"" << cx << "\" y=\"" << zero - 4 << "\" text-anchor=\"middle\" "
        << "fill=\"#777\">n/a</text>\n";
  }
  svg << "<text transform=\"translate(" << cx + 4 << "," << kTop + kPlotHeight + 12
      << ") rotate(-30)\" text-anchor=\"end\">" << XmlEscape(b.label) << "</text>\n";
}

}  // namespace

std::string BarChartSvg(const BarChart& chart) {
  const ValueAxis axis = AxisOf(chart);
  const std::vector<double> xs = BarPositions(chart);
  // The labels under the bars are turned by 30 degrees and end at their bar; the drawing grows to
  // the left and downwards until the longest reaches no further than its edges.
  double pad_left = 0.0, bottom = kBottom;
  for (size_t i = 0; i < chart.bars.size(); ++i) {
    const double length = LabelLength(chart.bars[i].label);
    pad_left = std::max(pad_left, length * kCos30 - (xs[i] + kBar / 2 + 4) + 4);
    bottom = std::max(bottom, 12 + length * kSin30 + 14);
  }
  const double width = kWidth + pad_left, height = kTop + kPlotHeight + bottom;

  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
      << "\" viewBox=\"" << -pad_left << " 0 " << width << " " << height
      << "\" font-family=\"sans-serif\" font-size=\"12\" role=\"img\">\n"
      << "<title>" << XmlEscape(chart.title) << "</title>\n"
      << "<text x=\"" << kWidth / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">"
      << XmlEscape(chart.title) << "</text>\n";
  WriteValueAxis(svg, chart, axis);
  const double zero = axis.Y(std::clamp(0.0, axis.low, axis.high));
  int colour = 0;
  for (size_t i = 0; i < chart.bars.size(); ++i) {
    if (i > 0 && chart.bars[i].group != chart.bars[i - 1].group) colour = 0;
    WriteBar(svg, chart.bars[i], xs[i], zero, axis, colour);
    ++colour;
  }
  svg << "<line x1=\"" << kLeft << "\" y1=\"" << zero << "\" x2=\"" << kWidth - kRight << "\" y2=\""
      << zero << "\" stroke=\"#333\"/>\n</svg>\n";
  return svg.str();
}

}  // namespace scalestudy::analysis
