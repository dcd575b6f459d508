#pragma once
// Minimal SVG charts for sweep results (any browser shows them): scatter plots with axes,
// ticks, labels and a color bar.
#include <string>
#include <vector>

namespace tendril {

struct ScatterPlot {
  std::string title, x_label, y_label, color_label;
  std::vector<double> x, y, color;  ///< one entry per point (color may be empty)
  /// per point (may be empty: all good): a failed point (not converged) is drawn as a black
  /// cross, left out of the color range, and counted in the legend
  std::vector<char> failed;
};

/// Writes the plot as an SVG file (atomically). Equal x/y scales, so shapes are not distorted.
void write_scatter_svg(const std::string& path, const ScatterPlot& plot);

/// Curves y(x), one per series (a design's metric against its load), with a legend.
struct CurvePlot {
  std::string title, x_label, y_label;
  struct Series {
    std::string label;
    std::vector<double> x, y;  ///< same length; non-finite points break the line
  };
  std::vector<Series> series;
  bool has_target = false;     ///< a horizontal dashed line at target_y, a marker at (target_x, target_y)
  double target_x = 0, target_y = 0;
  std::string target_label;
};

/// Writes the curves as an SVG file (atomically): axes, ticks, labels, a legend.
void write_curves_svg(const std::string& path, const CurvePlot& plot);

/// "Nice" tick values covering [lo, hi] (about `target` of them, steps of 1, 2 or 5 x 10^k).
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

}  // namespace tendril
