// Copyright meshres developers. MIT licence.
// Edge-length histogram in the style of Johnson & Hebert 1998, Figure 2.
// Axis ticks use the 1-2-5 "nice numbers" rule (Heckbert, "Nice Numbers for
// Graph Labels", Graphics Gems, 1990).
#include "core/metrics/histogram_svg.h"

#include "core/error.h"
#include "core/metrics/edge_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>
#include <string>

namespace meshres {

namespace {

std::string escape_xml(const std::string& s)
{
    std::string out;
    out.reserve(s.size());
    for (const char c : s)
    {
        switch (c)
        {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&apos;"; break;
        default: out += c;
        }
    }
    return out;
}

std::string fmt(const char* format, double x)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, format, x);
    return buf;
}

// Coordinates with two decimals: short and exact enough for pixels.
std::string px(double x) { return fmt("%.2f", x); }

// A 1, 2 or 5 times a power of ten near range / target_ticks.
double nice_step(double range, int target_ticks)
{
    if (!(range > 0.0))
        return 1.0;
    const double raw = range / target_ticks;
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    const double m = raw / p;
    return (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0) * p;
}

} // namespace

std::string histogram_svg(const std::vector<double>& lengths, const HistogramSvgOptions& o)
{
    if (o.bins == 0)
        throw InvalidArgument("histogram_svg: bins must be >= 1");
    if (!(o.width > 0.0) || !(o.height > 0.0))
        throw InvalidArgument("histogram_svg: width and height must be > 0");
    if (o.range_max && !(*o.range_max > 0.0))
        throw InvalidArgument("histogram_svg: range_max must be > 0");

    const EdgeLengthStats st = edge_length_stats(std::span<const double>(lengths));

    // Plot frame inside margins for the labels.
    const double left = 70.0, right = 20.0, top = o.title.empty() ? 20.0 : 40.0, bottom = 50.0;
    const double pw = std::max(1.0, o.width - left - right), ph = std::max(1.0, o.height - top - bottom);
    const double x0 = left, y0 = top + ph; // origin (bottom left) in SVG coordinates

    std::string svg;
    svg += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    svg += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + px(o.width) + "\" height=\"" + px(o.height) +
           "\" viewBox=\"0 0 " + px(o.width) + " " + px(o.height) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    svg += "<style>.bar{fill:#9aa7b8;stroke:#3b4a5e;stroke-width:0.5}.axis{stroke:#000;stroke-width:1}"
           ".median{stroke:#000;stroke-width:1.5}.quartile{stroke:#000;stroke-width:1;stroke-dasharray:5,4}"
           ".bounds{stroke:#b03030;stroke-width:1.5}.bound{fill:#fff;stroke:#b03030;stroke-width:1.5}</style>\n";
    if (!o.title.empty())
        svg += "<text x=\"" + px(o.width / 2) + "\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">" +
               escape_xml(o.title) + "</text>\n";

    if (st.count == 0)
    {
        svg += "<text x=\"" + px(x0 + pw / 2) + "\" y=\"" + px(top + ph / 2) +
               "\" text-anchor=\"middle\">no edges</text>\n</svg>\n";
        return svg;
    }

    // x range [0, upper]: robust upper end so one huge edge does not squash the plot.
    double upper = 0.0;
    if (o.range_max)
        upper = *o.range_max;
    else
    {
        upper = st.spread > 0.0 ? std::min(st.max, st.q3 + 3.0 * st.spread) : st.max;
        if (o.l_max)
            upper = std::max(upper, *o.l_max * 1.05);
        if (!(upper > 0.0))
            upper = 1.0; // all lengths zero
    }

    std::vector<std::size_t> counts(o.bins, 0);
    std::size_t overflow = 0;
    const double bin_width = upper / o.bins;
    for (const double x : lengths)
    {
        if (!(x <= upper)) // also catches NaN
        {
            ++overflow;
            continue;
        }
        const double b = std::floor(std::max(0.0, x) / bin_width);
        counts[std::min<std::size_t>(static_cast<std::size_t>(b), o.bins - 1)] += 1;
    }
    const std::size_t peak = *std::max_element(counts.begin(), counts.end());
    const double y_step = std::max(1.0, std::ceil(nice_step(static_cast<double>(std::max<std::size_t>(peak, 1)), 5)));
    const double y_top = std::max(y_step, std::ceil(static_cast<double>(peak) / y_step) * y_step);
    const auto sx = [&](double x) { return x0 + x / upper * pw; };
    const auto sy = [&](double c) { return y0 - c / y_top * ph; };

    // Bars.
    for (unsigned b = 0; b < o.bins; ++b)
    {
        if (counts[b] == 0)
            continue;
        const double h = static_cast<double>(counts[b]) / y_top * ph;
        svg += "<rect class=\"bar\" x=\"" + px(sx(b * bin_width)) + "\" y=\"" + px(y0 - h) + "\" width=\"" +
               px(pw / o.bins) + "\" height=\"" + px(h) + "\"><title>" + fmt("%.6g", b * bin_width) + " to " +
               fmt("%.6g", (b + 1) * bin_width) + ": " + std::to_string(counts[b]) + "</title></rect>\n";
    }

    // Axes with ticks.
    svg += "<line class=\"axis\" x1=\"" + px(x0) + "\" y1=\"" + px(y0) + "\" x2=\"" + px(x0 + pw) + "\" y2=\"" +
           px(y0) + "\"/>\n";
    svg += "<line class=\"axis\" x1=\"" + px(x0) + "\" y1=\"" + px(y0) + "\" x2=\"" + px(x0) + "\" y2=\"" + px(top) +
           "\"/>\n";
    const double x_step = nice_step(upper, 6);
    for (int i = 0; i * x_step <= upper * (1.0 + 1e-9); ++i)
    {
        const double x = i * x_step;
        svg += "<line class=\"axis\" x1=\"" + px(sx(x)) + "\" y1=\"" + px(y0) + "\" x2=\"" + px(sx(x)) + "\" y2=\"" +
               px(y0 + 5) + "\"/><text x=\"" + px(sx(x)) + "\" y=\"" + px(y0 + 18) + "\" text-anchor=\"middle\">" +
               fmt("%g", x) + "</text>\n";
    }
    for (int i = 0; i * y_step <= y_top * (1.0 + 1e-9); ++i)
    {
        const double c = i * y_step;
        svg += "<line class=\"axis\" x1=\"" + px(x0 - 5) + "\" y1=\"" + px(sy(c)) + "\" x2=\"" + px(x0) + "\" y2=\"" +
               px(sy(c)) + "\"/><text x=\"" + px(x0 - 8) + "\" y=\"" + px(sy(c) + 4) + "\" text-anchor=\"end\">" +
               fmt("%.0f", c) + "</text>\n";
    }
    svg += "<text x=\"" + px(x0 + pw / 2) + "\" y=\"" + px(o.height - 10) + "\" text-anchor=\"middle\">" +
           escape_xml(o.x_label) + "</text>\n";
    svg += "<text x=\"16\" y=\"" + px(top + ph / 2) + "\" text-anchor=\"middle\" transform=\"rotate(-90 16 " +
           px(top + ph / 2) + ")\">" + escape_xml(o.y_label) + "</text>\n";

    // Median (solid) and quartiles (dashed), clipped to the plot.
    const auto vline = [&](double x, const char* cls) {
        if (x > upper)
            return;
        svg += "<line class=\"" + std::string(cls) + "\" x1=\"" + px(sx(x)) + "\" y1=\"" + px(y0) + "\" x2=\"" +
               px(sx(x)) + "\" y2=\"" + px(top) + "\"/>\n";
    };
    vline(st.q1, "quartile");
    vline(st.q3, "quartile");
    vline(st.median, "median");
    const bool label_left = sx(st.median) > x0 + 0.6 * pw;
    svg += "<text class=\"median-label\" x=\"" + px(sx(std::min(st.median, upper)) + (label_left ? -6 : 6)) + "\" y=\"" +
           px(top + 14) + "\" text-anchor=\"" + (label_left ? "end" : "start") + "\">median = " +
           fmt("%.6g", st.median) + "</text>\n";
    svg += "<text x=\"" + px(x0 + pw) + "\" y=\"" + px(top + 30) + "\" text-anchor=\"end\" font-size=\"11\">q1 = " +
           fmt("%.6g", st.q1) + ", q3 = " + fmt("%.6g", st.q3) + ", n = " + std::to_string(st.count) + "</text>\n";

    // Requested bounds: a line from L_MIN to L_MAX with a box at each bound and at L0.
    if (o.l_min || o.l0 || o.l_max)
    {
        const double y = top + 0.25 * ph;
        const double a = std::min(upper, o.l_min.value_or(o.l0.value_or(o.l_max.value_or(0.0))));
        const double b = std::min(upper, o.l_max.value_or(o.l0.value_or(a)));
        svg += "<line class=\"bounds\" x1=\"" + px(sx(a)) + "\" y1=\"" + px(y) + "\" x2=\"" + px(sx(b)) + "\" y2=\"" +
               px(y) + "\"/>\n";
        const auto box = [&](const std::optional<double>& v, const char* name) {
            if (!v || *v > upper)
                return;
            svg += "<rect class=\"bound\" x=\"" + px(sx(*v) - 4) + "\" y=\"" + px(y - 4) +
                   "\" width=\"8\" height=\"8\"/><text x=\"" + px(sx(*v)) + "\" y=\"" + px(y - 8) +
                   "\" text-anchor=\"middle\" font-size=\"10\">" + name + "</text>\n";
        };
        box(o.l_min, "L_MIN");
        box(o.l0, "L0");
        box(o.l_max, "L_MAX");
    }

    if (overflow > 0)
        svg += "<text class=\"overflow\" x=\"" + px(x0 + pw) + "\" y=\"" + px(top + 44) +
               "\" text-anchor=\"end\" font-size=\"11\">" + std::to_string(overflow) + " edge" +
               (overflow == 1 ? "" : "s") + " &gt; " + fmt("%.6g", upper) + " not shown (max = " +
               fmt("%.6g", st.max) + ")</text>\n";
    svg += "</svg>\n";
    return svg;
}

std::string histogram_svg(const IndexedMesh& mesh, const HistogramSvgOptions& options)
{
    return histogram_svg(edge_lengths(mesh), options);
}

} // namespace meshres
