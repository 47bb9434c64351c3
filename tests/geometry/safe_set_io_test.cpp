// WKT and GeoJSON reading, the canonical WKT writer, and file handling. Every
// malformed input must be a diffeocert::Error whose message names the source
// and the place at fault.

#include <gtest/gtest.h>

#include <charconv>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "tests/geometry/geometry_test_util.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/error.h>

namespace diffeocert::geometry {
namespace {

using testing::MakeRing;
using testing::Polygon;
using testing::Rect;

constexpr auto kData = ExitCode::kDataError;

const char* const kSquareWithHoleWkt = "POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0), (2 2, 2 4, 4 4, 4 2, 2 2))";

// An independent GeoJSON writer for the round trip: 17 significant digits,
// rings closed by repeating vertex 0.
std::string Number(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::general, 17);
  return std::string(buffer, result.ptr);
}

std::string GeoJsonRing(const Ring& ring) {
  std::string out = "[";
  for (std::size_t k = 0; k <= ring.vertices.size(); ++k) {
    const Point2& p = ring.vertices[k % ring.vertices.size()];
    out += (k ? ", [" : "[") + Number(p.x()) + ", " + Number(p.y()) + "]";
  }
  return out + "]";
}

std::string GeoJsonMultiPolygon(const SafeSet& set) {
  std::string out = R"({"type": "MultiPolygon", "coordinates": [)";
  for (std::size_t i = 0; i < set.polygons().size(); ++i) {
    const PolygonWithHoles& polygon = set.polygons()[i];
    out += (i ? ", [" : "[") + GeoJsonRing(polygon.outer);
    for (const Ring& hole : polygon.holes) out += ", " + GeoJsonRing(hole);
    out += "]";
  }
  return out + "]}";
}

// A scratch directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::path(::testing::TempDir()) /
            ("geometry_io_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string Write(const std::string& name, const std::string& text) const {
    const std::string file = (path_ / name).string();
    std::ofstream(file, std::ios::binary) << text;
    return file;
  }
  std::string Path(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// ----------------------------------------------------------------------------
// WKT.

TEST(WktTest, PolygonWithHole) {
  const SafeSet set = SafeSet::ParseWkt(kSquareWithHoleWkt, "safe.wkt");
  EXPECT_EQ(set.source(), "safe.wkt");
  ASSERT_EQ(set.polygons().size(), 1u);
  EXPECT_EQ(set.polygons()[0].outer.vertices.size(), 4u);  // closing vertex dropped
  ASSERT_EQ(set.polygons()[0].holes.size(), 1u);
  EXPECT_DOUBLE_EQ(set.Area(), 96.0);
  EXPECT_EQ(set.Locate({3, 3}), Location::kOutside);
}

TEST(WktTest, MultiPolygonCaseAndWhitespace) {
  const SafeSet set =
      SafeSet::ParseWkt("  multipolygon(\n  ((0 0,1 0,1 1,0 1,0 0)),\n\t((2 0, 5 0, 5 2, 2 2, 2 0))\n)\n", "m.wkt");
  ASSERT_EQ(set.polygons().size(), 2u);
  EXPECT_DOUBLE_EQ(set.Area(), 1.0 + 6.0);
}

TEST(WktTest, NumberForms) {
  const SafeSet set = SafeSet::ParseWkt("POLYGON ((-1e0 -1, +1.5 -1, 1.5E+0 .5, -1 0.5, -1 -1))", "n.wkt");
  EXPECT_DOUBLE_EQ(set.Area(), 2.5 * 1.5);
}

TEST(WktTest, RingNotClosed) {
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 1 0, 1 1))", "safe.wkt"), kData,
                        "safe.wkt: polygon 0, outer ring (line 1, column 10): ring is not closed",
                        "(1, 1) differs from its first (0, 0)");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 9 0, 9 9, 0 9, 0 0), (1 1, 1 2, 2 2))", "safe.wkt"), kData,
                        "polygon 0, hole 0 (line 1, column 37): ring is not closed");
}

TEST(WktTest, NonFiniteCoordinate) {
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 1 0, nan 1, 0 0))", "safe.wkt"), kData,
                        "safe.wkt: polygon 0, outer ring, vertex 2 (line 1, column 21): "
                        "non-finite coordinate 'nan'");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 1 0, 1 -inf, 0 0))", "safe.wkt"), kData, "vertex 2",
                        "non-finite coordinate '-inf'");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 1e999 0, 1 1, 0 0))", "safe.wkt"), kData, "vertex 1",
                        "'1e999' is outside the range of double");
}

TEST(WktTest, SyntaxErrorsNameLineAndColumn) {
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 1 0 1, 1 1, 0 0))", "safe.wkt"), kData,
                        "safe.wkt: line 1, column 20: expected ',' or ')' in polygon 0, outer "
                        "ring, found '1' (vertices are 'x y' pairs separated by commas)");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 1 0,\n 1 x, 0 0))", "safe.wkt"), kData,
                        "polygon 0, outer ring, vertex 2 (line 2, column 4): 'x' is not a number");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 1 0, 1 1, 0 0)", "safe.wkt"), kData,
                        "line 1, column 30: expected ',' or ')' in polygon 0, found end of input");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 1 0, 1 1, 0 0)) x", "safe.wkt"), kData,
                        "line 1, column 32: unexpected text after the geometry: 'x'");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON (0 0, 1 0, 1 1, 0 0)", "safe.wkt"), kData,
                        "line 1, column 10: expected '(' to start polygon 0, outer ring, found '0'");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("", "safe.wkt"), kData,
                        "safe.wkt: line 1, column 1: expected POLYGON or MULTIPOLYGON, found end "
                        "of input");
}

TEST(WktTest, UnsupportedGeometry) {
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("LINESTRING (0 0, 1 1)", "safe.wkt"), kData,
                        "safe.wkt: line 1, column 1: unsupported geometry type 'LINESTRING'");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON EMPTY", "safe.wkt"), kData, "line 1, column 9: empty geometry");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON Z ((0 0 0, 1 0 0, 1 1 0, 0 0 0))", "safe.wkt"), kData,
                        "'Z' coordinates are not supported");
}

TEST(WktTest, GeometricErrorsNameTheRing) {
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 2 2, 2 0, 0 2, 0 0))", "safe.wkt"), kData,
                        "safe.wkt: polygon 0, outer ring: ring is self-intersecting (edges 0 and 2 "
                        "cross)");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 9 0, 9 9, 0 9, 0 0), (5 5, 6 5, 6 6, 5 5), "
                                          "(1 1, 3 3, 3 1, 1 3, 1 1))",
                                          "safe.wkt"),
                        kData, "safe.wkt: polygon 0, hole 1: ring is self-intersecting (edges 0 and 2 cross)");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseWkt("POLYGON ((0 0, 1 1, 0 0))", "safe.wkt"), kData,
                        "polygon 0, outer ring: ring has 2 distinct vertices");
  EXPECT_GEOMETRY_ERROR(
      SafeSet::ParseWkt("MULTIPOLYGON (((0 0, 2 0, 2 2, 0 2, 0 0)), ((1 1, 3 1, 3 3, 1 3, 1 1)))", "safe.wkt"), kData,
      "safe.wkt: polygon 1: touches or overlaps polygon 0");
}

// ----------------------------------------------------------------------------
// GeoJSON.

const char* const kSquareWithHoleGeoJson =
    R"({"type": "Polygon", "coordinates": [[[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]],)"
    R"( [[2, 2], [2, 4], [4, 4], [4, 2], [2, 2]]]})";

TEST(GeoJsonTest, Polygon) {
  const SafeSet set = SafeSet::ParseGeoJson(kSquareWithHoleGeoJson, "safe.geojson");
  EXPECT_DOUBLE_EQ(set.Area(), 96.0);
  EXPECT_EQ(set.polygons()[0].outer.vertices.size(), 4u);
}

TEST(GeoJsonTest, MultiPolygonFeatureAndCollection) {
  const std::string multi = R"({"type": "MultiPolygon", "coordinates": [[[[0, 0], [1, 0], [1, 1], [0, 0]]],)"
                            R"( [[[5, 5], [7, 5], [7, 7], [5, 7], [5, 5]]]]})";
  EXPECT_DOUBLE_EQ(SafeSet::ParseGeoJson(multi, "m.geojson").Area(), 0.5 + 4.0);

  const std::string feature = R"({"type": "Feature", "properties": {"name": "room"},)"
                              R"( "geometry": )" +
                              std::string(kSquareWithHoleGeoJson) + "}";
  EXPECT_DOUBLE_EQ(SafeSet::ParseGeoJson(feature, "f.geojson").Area(), 96.0);

  // The second feature's triangle lies on the first feature's square: the
  // message names both by index and by JSON path.
  const std::string collection = R"({"type": "FeatureCollection", "features": [)" + feature +
                                 R"(, {"type": "Feature", "properties": null, "geometry": )" + multi + "}]}";
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson(collection, "c.geojson"), kData,
                        "c.geojson: polygon 1 ($.features[1].geometry.coordinates[0]): touches or "
                        "overlaps polygon 0 ($.features[0].geometry.coordinates)");

  const std::string disjoint =
      R"({"type": "FeatureCollection", "features": [)"
      R"({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": )"
      R"([[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]]}},)"
      R"({"type": "Feature", "geometry": {"type": "MultiPolygon", "coordinates": )"
      R"([[[[2, 0], [3, 0], [3, 1], [2, 0]]], [[[4, 0], [6, 0], [6, 2], [4, 2], [4, 0]]]]}}]})";
  const SafeSet set = SafeSet::ParseGeoJson(disjoint, "c.geojson");
  EXPECT_EQ(set.polygons().size(), 3u);
  EXPECT_DOUBLE_EQ(set.Area(), 1.0 + 0.5 + 4.0);
}

TEST(GeoJsonTest, AltitudeIsIgnored) {
  const SafeSet set = SafeSet::ParseGeoJson(
      R"({"type": "Polygon", "coordinates": [[[0, 0, 5], [2, 0, 5], [2, 2, 5], [0, 0, 5]]]})", "z.geojson");
  EXPECT_DOUBLE_EQ(set.Area(), 2.0);
}

TEST(GeoJsonTest, BadJson) {
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson(R"({"type": "Polygon", )", "safe.geojson"), kData,
                        "safe.geojson: invalid JSON: parse error at line 1, column 21");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson("", "safe.geojson"), kData, "safe.geojson: invalid JSON");
}

TEST(GeoJsonTest, NonFiniteCoordinate) {
  // NaN is not JSON (Python writes it anyway): a parse error with a hint.
  EXPECT_GEOMETRY_ERROR(
      SafeSet::ParseGeoJson(R"({"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [NaN, 1], [0, 0]]]})",
                            "safe.geojson"),
      kData, "safe.geojson: invalid JSON", "line 1, column 55", "non-finite number 'NaN'");
  // So is a literal that overflows double.
  EXPECT_GEOMETRY_ERROR(
      SafeSet::ParseGeoJson(R"({"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1e999, 1], [0, 0]]]})",
                            "safe.geojson"),
      kData, "safe.geojson: invalid JSON: number overflow parsing '1e999'", "coordinates must be finite");
}

TEST(GeoJsonTest, UnknownType) {
  EXPECT_GEOMETRY_ERROR(
      SafeSet::ParseGeoJson(R"({"type": "LineString", "coordinates": [[0, 0], [1, 1]]})", "safe.geojson"), kData,
      "safe.geojson: $.type: unsupported GeoJSON type \"LineString\"",
      "expected Polygon, MultiPolygon, Feature or FeatureCollection");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson(R"({"type": "FeatureCollection", "features": [{"type": "Feature",)"
                                              R"( "geometry": {"type": "Point", "coordinates": [0, 0]}}]})",
                                              "safe.geojson"),
                        kData, "$.features[0].geometry.type: unsupported GeoJSON type \"Point\"",
                        "expected Polygon or MultiPolygon");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson(R"({"type": "FeatureCollection", "features": [)" +
                                                  std::string(kSquareWithHoleGeoJson) + "]}",
                                              "safe.geojson"),
                        kData, "$.features[0].type: unsupported GeoJSON type \"Polygon\" (expected Feature)");
  // The type is the input's: quoted printable and short, so the message stays one line
  // (a newline in it was the geojson fuzzer's finding, stop 18).
  const std::string with_newline = R"({"type": "MultiPolygo\n)" + std::string(100, 'x') + R"(", "coordinates": []})";
  try {
    SafeSet::ParseGeoJson(with_newline, "safe.geojson");
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_NE(what.find("unsupported GeoJSON type \"MultiPolygo\\x0axxx"), std::string::npos) << what;
    EXPECT_NE(what.find("...\" (expected Polygon"), std::string::npos) << what;
  }
}

TEST(GeoJsonTest, StructuralErrorsNameTheField) {
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson(R"({"type": "Polygon"})", "g.json"), kData,
                        "g.json: $: missing member \"coordinates\"");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson(R"({"coordinates": []})", "g.json"), kData,
                        "g.json: $: missing member \"type\"");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson("[1, 2]", "g.json"), kData,
                        "g.json: $: expected a GeoJSON object, found an array of 2 elements");
  EXPECT_GEOMETRY_ERROR(
      SafeSet::ParseGeoJson(R"({"type": "Polygon", "coordinates": [[[0, 0], [1], [1, 1], [0, 0]]]})", "g.json"), kData,
      "g.json: $.coordinates[0][1]: expected a position [x, y]");
  EXPECT_GEOMETRY_ERROR(
      SafeSet::ParseGeoJson(R"({"type": "Polygon", "coordinates": [[[0, 0], ["1", 0], [1, 1], [0, 0]]]})", "g.json"),
      kData, "g.json: $.coordinates[0][1][0]: expected a number, found a string");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson(R"({"type": "Polygon", "coordinates": []})", "g.json"), kData,
                        "g.json: $.coordinates: the polygon has no rings");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson(R"({"type": "Feature", "geometry": null})", "g.json"), kData,
                        "g.json: $.geometry: the feature has no geometry (null)");
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson(R"({"type": "FeatureCollection", "features": []})", "g.json"), kData,
                        "g.json: $: no polygons");
}

TEST(GeoJsonTest, RingNotClosed) {
  EXPECT_GEOMETRY_ERROR(
      SafeSet::ParseGeoJson(R"({"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1]]]})", "g.json"), kData,
      "g.json: $.coordinates[0] (polygon 0 ($.coordinates), outer ring): ring is not closed");
}

TEST(GeoJsonTest, GeometricErrorsNamePolygonAndPath) {
  const std::string text =
      R"({"type": "FeatureCollection", "features": [)"
      R"({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": )"
      R"([[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]]}},)"
      R"({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": )"
      R"([[[2, 0], [9, 0], [9, 9], [2, 9], [2, 0]], [[3, 3], [5, 5], [5, 3], [3, 5], [3, 3]]]}}]})";
  EXPECT_GEOMETRY_ERROR(SafeSet::ParseGeoJson(text, "g.json"), kData,
                        "g.json: polygon 1 ($.features[1].geometry.coordinates), hole 0: ring is "
                        "self-intersecting (edges 0 and 2 cross)");
}

// ----------------------------------------------------------------------------
// Canonical WKT and round trips.

TEST(ToWktTest, CanonicalText) {
  const SafeSet corridor = SafeSet::Corridor();
  EXPECT_EQ(corridor.ToWkt(),
            "POLYGON ((-8 -8, -2 -8, -2 0, -4 0, -4 -4, -6 -4, -6 4, 6 4, 6 -4, 4 -4, 4 0, 2 0, "
            "2 -8, 8 -8, 8 8, -8 8, -8 -8))");
  // 17 significant digits; holes clockwise after normalisation; -0 prints as 0.
  const SafeSet set =
      SafeSet::FromPolygons({Polygon(Rect(-0.0, 0, 0.1, 1.0 / 3.0)), Polygon(Rect(5, 5, 6, 6))}, "test");
  EXPECT_EQ(set.ToWkt(),
            "MULTIPOLYGON (((0 0, 0.10000000000000001 0, 0.10000000000000001 0.33333333333333331, "
            "0 0.33333333333333331, 0 0)), ((5 5, 6 5, 6 6, 5 6, 5 5)))");
  EXPECT_EQ(SafeSet::ParseWkt(kSquareWithHoleWkt, "w").ToWkt(), kSquareWithHoleWkt);
}

TEST(RoundTripTest, WktOfCorridor) {
  const SafeSet corridor = SafeSet::Corridor();
  const SafeSet back = SafeSet::ParseWkt(corridor.ToWkt(), "corridor.wkt");
  EXPECT_EQ(back.polygons()[0].outer.vertices, corridor.polygons()[0].outer.vertices);
  EXPECT_EQ(back.ToWkt(), corridor.ToWkt());
  EXPECT_DOUBLE_EQ(back.Area(), 160.0);
}

TEST(RoundTripTest, GeoJsonOfCorridor) {
  const SafeSet corridor = SafeSet::Corridor();
  const SafeSet back = SafeSet::ParseGeoJson(GeoJsonMultiPolygon(corridor), "corridor.geojson");
  EXPECT_EQ(back.ToWkt(), corridor.ToWkt());
  EXPECT_DOUBLE_EQ(back.Area(), 160.0);
}

TEST(RoundTripTest, AwkwardDoublesSurvive) {
  const Ring outer = MakeRing({{0.1, 0.2}, {1e-300, 0.7}, {-1.0 / 3.0, 123456789.123456789}});
  const SafeSet set = SafeSet::FromPolygons({Polygon(outer)}, "test");
  const SafeSet via_wkt = SafeSet::ParseWkt(set.ToWkt(), "w");
  const SafeSet via_json = SafeSet::ParseGeoJson(GeoJsonMultiPolygon(set), "j");
  EXPECT_EQ(via_wkt.polygons()[0].outer.vertices, set.polygons()[0].outer.vertices);
  EXPECT_EQ(via_json.polygons()[0].outer.vertices, set.polygons()[0].outer.vertices);
}

// ----------------------------------------------------------------------------
// Files.

TEST(ReadFileTest, MissingFileIsNoInput) {
  const TempDir dir;
  const std::string path = dir.Path("absent.wkt");
  EXPECT_GEOMETRY_ERROR(SafeSet::ReadFile(path), ExitCode::kNoInput, path + ": no such file");
  EXPECT_GEOMETRY_ERROR(SafeSet::ReadFile(dir.Path("")), ExitCode::kNoInput, "is a directory");
}

TEST(ReadFileTest, DetectsFormat) {
  const TempDir dir;
  const SafeSet wkt = SafeSet::ReadFile(dir.Write("safe.wkt", kSquareWithHoleWkt + std::string("\n")));
  EXPECT_EQ(wkt.source(), dir.Path("safe.wkt"));
  EXPECT_DOUBLE_EQ(wkt.Area(), 96.0);
  const SafeSet json =
      SafeSet::ReadFile(dir.Write("safe.txt", "\xEF\xBB\xBF\n  " + std::string(kSquareWithHoleGeoJson)));
  EXPECT_DOUBLE_EQ(json.Area(), 96.0);
}

TEST(ReadFileTest, ErrorsNameThePath) {
  const TempDir dir;
  const std::string empty = dir.Write("empty.wkt", " \n");
  EXPECT_GEOMETRY_ERROR(SafeSet::ReadFile(empty), kData, empty + ": the file is empty");
  const std::string bad = dir.Write("bad.wkt", "POLYGON ((0 0, 1 0, 1 1))");
  EXPECT_GEOMETRY_ERROR(SafeSet::ReadFile(bad), kData,
                        bad + ": polygon 0, outer ring (line 1, column 10): ring is not closed");
  const std::string bad_json = dir.Write("bad.geojson", "{\"type\": ");
  EXPECT_GEOMETRY_ERROR(SafeSet::ReadFile(bad_json), kData, bad_json + ": invalid JSON");
}

}  // namespace
}  // namespace diffeocert::geometry
