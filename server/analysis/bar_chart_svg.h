// A bar chart with error bars as a standalone SVG document, in the style of the paper's figure 5:
// one bar per condition (mean), a whisker of +- one standard error, the value axis with ticks.
#ifndef SERVER_ANALYSIS_BAR_CHART_SVG_H_
#define SERVER_ANALYSIS_BAR_CHART_SVG_H_

#include <optional>
#include <string>
#include <vector>

namespace scalestudy::analysis {

struct Bar {
  std::string label;
  double value = 0.0;  // NaN: no bar ("n/a")
  double error = 0.0;  // half-length of the whisker; NaN or 0: none
  int group = 0;       // bars of one group stand together, groups apart
};

struct BarChart {
  std::string title;
  std::string value_label;  // the value axis
  std::vector<Bar> bars;
  // The value axis range; by default from the data and 0, widened to round ticks.
  std::optional<double> min, max;
};

std::string BarChartSvg(const BarChart& chart);

// Text made safe inside XML and HTML elements and attribute values.
std::string XmlEscape(const std::string& text);

}  // namespace scalestudy::analysis

#endif  // SERVER_ANALYSIS_BAR_CHART_SVG_H_
