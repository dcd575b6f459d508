#include "engine/output/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/output/write_results.hpp"

namespace tendril {

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo)) {
    const double d = std::max(std::abs(lo) * 0.1, 1.0);
    lo -= d, hi += d;
  }
  const double raw = (hi - lo) / std::max(target, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) t.push_back(std::abs(v) < 1e-12 * step ? 0 : v);
  return t;
}

namespace {

// A perceptually ordered blue-green-yellow ramp (viridis-like), t in [0, 1].
std::string ramp(double t) {
  static const double c[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  t = std::clamp(t, 0.0, 1.0) * 4;
  const int i = std::min(int(t), 3);
  const double f = t - i;
  char buf[16];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", int(c[i][0] + f * (c[i + 1][0] - c[i][0])),
                int(c[i][1] + f * (c[i + 1][1] - c[i][1])), int(c[i][2] + f * (c[i + 1][2] - c[i][2])));
  return buf;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string escape(const std::string& s) {
  std::string o;
  for (char ch : s) o += ch == '<' ? "&lt;" : ch == '>' ? "&gt;" : ch == '&' ? "&amp;" : std::string(1, ch);
  return o;
}

}  // namespace

void write_scatter_svg(const std::string& path, const ScatterPlot& p) {
  const double W = 640, H = 560, left = 80, right = 110, top = 50, bottom = 70;
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY, c0 = INFINITY, c1 = -INFINITY;
  for (std::size_t i = 0; i < p.x.size(); ++i) {
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i])) continue;
    x0 = std::min(x0, p.x[i]), x1 = std::max(x1, p.x[i]), y0 = std::min(y0, p.y[i]), y1 = std::max(y1, p.y[i]);
    const bool bad = i < p.failed.size() && p.failed[i];
    if (!bad && i < p.color.size() && std::isfinite(p.color[i])) c0 = std::min(c0, p.color[i]), c1 = std::max(c1, p.color[i]);
  }
  if (!std::isfinite(x0)) x0 = y0 = 0, x1 = y1 = 1;
  // equal scales: pad the shorter range
  const double pw = W - left - right, ph = H - top - bottom;
  double sx = std::max(x1 - x0, 1e-12), sy = std::max(y1 - y0, 1e-12);
  const double scale = std::max(sx / pw, sy / ph) * 1.1;
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  x0 = cx - 0.5 * pw * scale, x1 = cx + 0.5 * pw * scale, y0 = cy - 0.5 * ph * scale, y1 = cy + 0.5 * ph * scale;
  auto X = [&](double v) { return left + (v - x0) / (x1 - x0) * pw; };
  auto Y = [&](double v) { return top + ph - (v - y0) / (y1 - y0) * ph; };
  std::string s = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fmt(W) +
                  "\" height=\"" + fmt(H) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s += "<text x=\"" + fmt(W / 2) + "\" y=\"28\" text-anchor=\"middle\" font-size=\"15\">" + escape(p.title) + "</text>\n";
  s += "<rect x=\"" + fmt(left) + "\" y=\"" + fmt(top) + "\" width=\"" + fmt(pw) + "\" height=\"" + fmt(ph) +
       "\" fill=\"none\" stroke=\"black\"/>\n";
  for (double t : nice_ticks(x0, x1))
    s += "<line x1=\"" + fmt(X(t)) + "\" y1=\"" + fmt(top + ph) + "\" x2=\"" + fmt(X(t)) + "\" y2=\"" + fmt(top + ph + 5) +
         "\" stroke=\"black\"/><text x=\"" + fmt(X(t)) + "\" y=\"" + fmt(top + ph + 19) + "\" text-anchor=\"middle\">" +
         fmt(t) + "</text>\n";
  for (double t : nice_ticks(y0, y1))
    s += "<line x1=\"" + fmt(left - 5) + "\" y1=\"" + fmt(Y(t)) + "\" x2=\"" + fmt(left) + "\" y2=\"" + fmt(Y(t)) +
         "\" stroke=\"black\"/><text x=\"" + fmt(left - 8) + "\" y=\"" + fmt(Y(t) + 4) + "\" text-anchor=\"end\">" + fmt(t) +
         "</text>\n";
  s += "<text x=\"" + fmt(left + pw / 2) + "\" y=\"" + fmt(H - 22) + "\" text-anchor=\"middle\">" + escape(p.x_label) + "</text>\n";
  s += "<text transform=\"translate(22," + fmt(top + ph / 2) + ") rotate(-90)\" text-anchor=\"middle\">" + escape(p.y_label) +
       "</text>\n";
  const bool colored = std::isfinite(c0);
  int n_failed = 0;
  for (std::size_t i = 0; i < p.x.size(); ++i) {
    if (i < p.failed.size() && p.failed[i]) {
      ++n_failed;
      if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i])) continue;
      s += "<path class=\"failed\" d=\"M" + fmt(X(p.x[i]) - 3) + " " + fmt(Y(p.y[i]) - 3) + "l6 6m0 -6l-6 6\" stroke=\"black\" "
           "stroke-width=\"1.2\"/>\n";
      continue;
    }
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i])) continue;
    const double t = colored && c1 > c0 && i < p.color.size() ? (p.color[i] - c0) / (c1 - c0) : 0.5;
    s += "<circle cx=\"" + fmt(X(p.x[i])) + "\" cy=\"" + fmt(Y(p.y[i])) + "\" r=\"2.5\" fill=\"" + ramp(t) + "\"/>\n";
  }
  if (n_failed > 0)  // legend for the failed points
    s += "<path d=\"M" + fmt(left + 6) + " " + fmt(H - 12) + "l6 6m0 -6l-6 6\" stroke=\"black\" stroke-width=\"1.2\"/>"
         "<text x=\"" + fmt(left + 18) + "\" y=\"" + fmt(H - 3) + "\">not converged (" + std::to_string(n_failed) +
         ", last state shown where finite)</text>\n";
  if (colored) {  // color bar
    const double bx = W - right + 25, bw = 16;
    for (int k = 0; k < 50; ++k)
      s += "<rect x=\"" + fmt(bx) + "\" y=\"" + fmt(top + ph * (1 - (k + 1) / 50.0)) + "\" width=\"" + fmt(bw) + "\" height=\"" +
           fmt(ph / 50.0 + 0.5) + "\" fill=\"" + ramp((k + 0.5) / 50) + "\"/>\n";
    for (double t : nice_ticks(c0, c1, 5)) {
      if (t < c0 || t > c1) continue;
      const double yy = top + ph * (1 - (c1 > c0 ? (t - c0) / (c1 - c0) : 0.5));
      s += "<text x=\"" + fmt(bx + bw + 4) + "\" y=\"" + fmt(yy + 4) + "\">" + fmt(t) + "</text>\n";
    }
    s += "<text transform=\"translate(" + fmt(bx + bw / 2) + "," + fmt(top - 10) + ")\" text-anchor=\"middle\">" +
         escape(p.color_label) + "</text>\n";
  }
  s += "</svg>\n";
  write_file_atomic(path, s);
}

namespace {

// A categorical palette (distinct hues, readable on white) for the series of a curve plot.
std::string series_color(std::size_t i) {
  static const char* c[10] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                              "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
  return c[i % 10];
}

}  // namespace

void write_curves_svg(const std::string& path, const CurvePlot& p) {
  const double W = 720, H = 480, left = 80, right = 200, top = 50, bottom = 60;
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& se : p.series)
    for (std::size_t i = 0; i < se.x.size() && i < se.y.size(); ++i)
      if (std::isfinite(se.x[i]) && std::isfinite(se.y[i]))
        x0 = std::min(x0, se.x[i]), x1 = std::max(x1, se.x[i]), y0 = std::min(y0, se.y[i]), y1 = std::max(y1, se.y[i]);
  if (p.has_target) x0 = std::min(x0, p.target_x), x1 = std::max(x1, p.target_x), y0 = std::min(y0, p.target_y), y1 = std::max(y1, p.target_y);
  if (!std::isfinite(x0)) x0 = y0 = 0, x1 = y1 = 1;
  if (!(x1 > x0)) x0 -= 0.5, x1 += 0.5;
  if (!(y1 > y0)) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad, y1 += pad;
  const std::vector<double> xt = nice_ticks(x0, x1), yt = nice_ticks(y0, y1);
  if (!xt.empty()) x0 = std::min(x0, xt.front()), x1 = std::max(x1, xt.back());
  if (!yt.empty()) y0 = std::min(y0, yt.front()), y1 = std::max(y1, yt.back());
  const double pw = W - left - right, ph = H - top - bottom;
  auto X = [&](double v) { return left + (v - x0) / (x1 - x0) * pw; };
  auto Y = [&](double v) { return top + ph - (v - y0) / (y1 - y0) * ph; };
  std::string s = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fmt(W) +
                  "\" height=\"" + fmt(H) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s += "<text x=\"" + fmt(left + pw / 2) + "\" y=\"28\" text-anchor=\"middle\" font-size=\"15\">" + escape(p.title) + "</text>\n";
  s += "<rect x=\"" + fmt(left) + "\" y=\"" + fmt(top) + "\" width=\"" + fmt(pw) + "\" height=\"" + fmt(ph) +
       "\" fill=\"none\" stroke=\"black\"/>\n";
  for (double t : xt)
    s += "<line x1=\"" + fmt(X(t)) + "\" y1=\"" + fmt(top + ph) + "\" x2=\"" + fmt(X(t)) + "\" y2=\"" + fmt(top + ph + 5) +
         "\" stroke=\"black\"/><text x=\"" + fmt(X(t)) + "\" y=\"" + fmt(top + ph + 19) + "\" text-anchor=\"middle\">" +
         fmt(t) + "</text>\n";
  for (double t : yt)
    s += "<line x1=\"" + fmt(left - 5) + "\" y1=\"" + fmt(Y(t)) + "\" x2=\"" + fmt(left) + "\" y2=\"" + fmt(Y(t)) +
         "\" stroke=\"black\"/><line x1=\"" + fmt(left) + "\" y1=\"" + fmt(Y(t)) + "\" x2=\"" + fmt(left + pw) + "\" y2=\"" +
         fmt(Y(t)) + "\" stroke=\"#e0e0e0\"/><text x=\"" + fmt(left - 8) + "\" y=\"" + fmt(Y(t) + 4) +
         "\" text-anchor=\"end\">" + fmt(t) + "</text>\n";
  s += "<text x=\"" + fmt(left + pw / 2) + "\" y=\"" + fmt(H - 18) + "\" text-anchor=\"middle\">" + escape(p.x_label) + "</text>\n";
  s += "<text transform=\"translate(22," + fmt(top + ph / 2) + ") rotate(-90)\" text-anchor=\"middle\">" + escape(p.y_label) +
       "</text>\n";
  if (p.has_target) {
    s += "<line x1=\"" + fmt(left) + "\" y1=\"" + fmt(Y(p.target_y)) + "\" x2=\"" + fmt(left + pw) + "\" y2=\"" +
         fmt(Y(p.target_y)) + "\" stroke=\"black\" stroke-dasharray=\"6,4\"/>\n";
    s += "<circle class=\"target\" cx=\"" + fmt(X(p.target_x)) + "\" cy=\"" + fmt(Y(p.target_y)) +
         "\" r=\"5\" fill=\"none\" stroke=\"black\" stroke-width=\"2\"/>\n";
  }
  for (std::size_t k = 0; k < p.series.size(); ++k) {
    const auto& se = p.series[k];
    std::string d;
    bool pen = false;
    for (std::size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
      if (!std::isfinite(se.x[i]) || !std::isfinite(se.y[i])) {
        pen = false;
        continue;
      }
      d += (pen ? " L" : " M") + fmt(X(se.x[i])) + "," + fmt(Y(se.y[i]));
      pen = true;
    }
    s += "<path class=\"series\" d=\"" + d + "\" fill=\"none\" stroke=\"" + series_color(k) + "\" stroke-width=\"1.8\"/>\n";
    // legend entry
    const double ly = top + 10 + 18 * double(k);
    s += "<line x1=\"" + fmt(W - right + 15) + "\" y1=\"" + fmt(ly) + "\" x2=\"" + fmt(W - right + 40) + "\" y2=\"" + fmt(ly) +
         "\" stroke=\"" + series_color(k) + "\" stroke-width=\"2\"/><text x=\"" + fmt(W - right + 46) + "\" y=\"" + fmt(ly + 4) +
         "\">" + escape(se.label) + "</text>\n";
  }
  if (p.has_target) {
    const double ly = top + 10 + 18 * double(p.series.size());
    s += "<line x1=\"" + fmt(W - right + 15) + "\" y1=\"" + fmt(ly) + "\" x2=\"" + fmt(W - right + 40) + "\" y2=\"" + fmt(ly) +
         "\" stroke=\"black\" stroke-dasharray=\"6,4\"/><text x=\"" + fmt(W - right + 46) + "\" y=\"" + fmt(ly + 4) + "\">" +
         escape(p.target_label) + "</text>\n";
  }
  s += "</svg>\n";
  write_file_atomic(path, s);
}

}  // namespace tendril
