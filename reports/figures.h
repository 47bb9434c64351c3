// The certificate's figures as standalone SVG documents, drawn from the
// certificate JSON alone (its "figures" data, safe_set.wkt and properties):
//
//   world      world space, as the paper's Fig. 1 left: the safe set, the boundary
//              of X', the witness, planner trajectories to the training goal and
//              to an unseen goal
//   zspace     z-space, as Fig. 1 right: the ball B(c, r), the image of the safe
//              set's boundary, the trajectories (straight lines)
//   clearance  |g(x) - c| along the boundary's arc length, with r and the witness
//   leak       violated runs: where g^{-1}(B) leaks out of the safe set
//   sigma-min  X' shaded by certified sigma_min(G) (figures.sigma_min_raster)
//
// A figure whose data is absent is left out. Never throws on malformed figure
// data: what cannot be drawn is skipped (the HTML report says so).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace diffeocert::reports {

struct Figure {
  std::string name;  // "world", "zspace", "clearance", "leak", "sigma-min"
  std::string file;  // "figure-world.svg", ...
  std::string title;
  std::string caption;  // a sentence: what is drawn, in words
  std::string svg;      // "<svg xmlns=...>...</svg>"
};

// `id_prefix` keeps element ids unique when several figures share a page.
std::vector<Figure> RenderFigures(const nlohmann::json& certificate, const std::string& id_prefix = "fig");

// Every file name RenderFigures can produce ("figure-world.svg", ...), so a
// writer can remove the ones a previous run left and this run did not draw.
const std::vector<std::string>& AllFigureFiles();

// A standalone SVG file: XML declaration + the figure.
std::string StandaloneSvg(const Figure& figure);

}  // namespace diffeocert::reports
