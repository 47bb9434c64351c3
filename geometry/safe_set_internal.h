// Internal interface between the text readers (safe_set_io.cpp) and the
// validating constructor (safe_set.cpp). Not part of the public API; like the
// public header it stays free of CGAL.
#pragma once

#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>

namespace diffeocert::geometry::internal {

// Polygons as read from text, before validation: the repeated closing vertex
// of every ring is already checked and dropped. labels[i] names polygon i in
// error messages, e.g. "polygon 2" (WKT) or "polygon 2 ($.features[1].geometry
// .coordinates)" (GeoJSON, where ring r is [r] of that array and vertex v is
// [r][v]).
struct ParsedPolygons {
  std::vector<PolygonWithHoles> polygons;
  std::vector<std::string> labels;
};

ParsedPolygons ParseWktPolygons(const std::string& text, const std::string& source);
ParsedPolygons ParseGeoJsonPolygons(const std::string& text, const std::string& source);

// "polygon 3".
std::string PolygonLabel(int polygon);
// "outer ring" for ring 0, "hole k" for ring k + 1 (BoundaryEdge::ring numbering).
std::string RingName(int ring);
// Shortest text that reads back to the same double, e.g. "0.1", "-8", "nan".
std::string FormatNumber(double value);
// "(x, y)" with FormatNumber coordinates.
std::string FormatPoint(const Point2& p);

}  // namespace diffeocert::geometry::internal
