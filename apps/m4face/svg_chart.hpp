// Line charts as SVG text, for the tables m4face fap sweep writes.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace m4f::app {

struct ChartSeries {
  std::string label;
  std::vector<std::pair<double, double>> points;  // (x, y); points that are not finite are left out
  int color = -1;       // an index into the palette; -1: the series' own position
  bool dashed = false;  // e.g. a variant of the series with the same color
};

struct ChartLayout {
  std::string title, x_label, y_label;
  bool y_from_zero = true;  // the y axis starts at 0 (rates); false: at the data (PSNR)
};

std::string line_chart_svg(const ChartLayout& layout, const std::vector<ChartSeries>& series);

}  // namespace m4f::app
