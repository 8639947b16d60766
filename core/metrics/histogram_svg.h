// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// An edge-length histogram as a standalone SVG document, drawn like Figure 2
/// of Johnson & Hebert 1998: bars, the median (the mesh resolution) as a solid
/// line labelled "median = …", the quartiles as dashed lines and, optionally,
/// the requested bounds L_MIN, L0, L_MAX as a line with boxes (as in their
/// Figures 11–14).

#include "core/indexed_mesh.h"

#include <optional>
#include <string>
#include <vector>

namespace meshres {

/// Appearance and content of histogram_svg. Lengths in the mesh's unit,
/// sizes in SVG user units (pixels).
struct HistogramSvgOptions
{
    unsigned bins = 50;       ///< number of bars (>= 1)
    double width = 640.0;     ///< whole image (> 0)
    double height = 400.0;    ///< whole image (> 0)
    std::string title;        ///< drawn above the plot when non-empty
    std::string x_label = "edge length";
    std::string y_label = "count";
    /// Upper end of the x axis (the lower end is 0). Default: the robust
    /// q3 + 3 (q3 - q1), capped at the largest length (and widened to show
    /// l_max). Longer edges are not drawn; a note says how many.
    std::optional<double> range_max;
    std::optional<double> l_min; ///< requested lower bound on edge length
    std::optional<double> l0;    ///< requested resolution
    std::optional<double> l_max; ///< requested upper bound on edge length
};

/// SVG (UTF-8, with xmlns and viewBox) of the histogram of `lengths`.
/// The median label reads "median = X" with X printed by "%.6g", e.g.
/// "median = 0.0130223". Each bar is one `<rect class="bar">` (empty bins draw
/// nothing). Text is XML-escaped. An empty `lengths` gives a valid image
/// saying "no edges".
/// \throws InvalidArgument if bins == 0, width or height <= 0, or range_max <= 0.
std::string histogram_svg(const std::vector<double>& lengths, const HistogramSvgOptions& options = {});

/// Same for the unique edges of `mesh` (see edge_lengths).
/// \throws InvalidArgument as above or for out-of-range vertex indices.
std::string histogram_svg(const IndexedMesh& mesh, const HistogramSvgOptions& options = {});

} // namespace meshres
