#pragma once
// Minimal SVG charts for sweep results (any browser shows them): scatter plots with axes,
// ticks, labels and a color bar.
#include <string>
#include <vector>

namespace tendril {

struct ScatterPlot {
  std::string title, x_label, y_label, color_label;
  std::vector<double> x, y, color;  ///< one entry per point (color may be empty)
};

/// Writes the plot as an SVG file (atomically). Equal x/y scales, so shapes are not distorted.
void write_scatter_svg(const std::string& path, const ScatterPlot& plot);

/// "Nice" tick values covering [lo, hi] (about `target` of them, steps of 1, 2 or 5 x 10^k).
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

}  // namespace tendril
