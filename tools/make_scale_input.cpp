// diffeocert-make-input: writes the large inputs of the scale benchmarks.
//   diffeocert-make-input polygon --vertices N [--amplitude A] [--seed S] --out F.wkt
//   diffeocert-make-input map [--length L] [--resolution R] [--seed S] [--png] --out DIR/NAME
//     (writes DIR/NAME.yaml and DIR/NAME.pgm or .png)
//   diffeocert-make-input boundary-samples [--count N] [--safe-set F] --out F.csv
//     (N points evenly by arc length on the boundary, world coordinates, CSV x,y:
//     what the paper's code evaluates to estimate the level; the corridor by default)
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "tools/scale_inputs.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>

int main(int argc, char** argv) {
  using namespace diffeocert;
  CLI::App app("Generators of large safe sets and occupancy maps for the scale benchmarks");
  app.require_subcommand(1);
  auto* poly = app.add_subcommand("polygon", "The corridor with N vertices on noisy walls (WKT)");
  int vertices = 100000;
  double amplitude = 1e-3;
  uint64_t seed = 1;
  std::string out;
  poly->add_option("--vertices", vertices, "Vertices of the ring")->capture_default_str();
  poly->add_option("--amplitude", amplitude, "Largest inward push of a vertex (metres)")->capture_default_str();
  poly->add_option("--seed", seed, "Random seed")->capture_default_str();
  poly->add_option("--out", out, "Output WKT file")->required();
  auto* map = app.add_subcommand("map", "A building floor as a ROS map_server map (YAML + PGM/PNG)");
  tools::BuildingMapOptions mo;
  bool png = false;
  map->add_option("--length", mo.length, "Building length (metres)")->capture_default_str();
  map->add_option("--resolution", mo.resolution, "Metres per cell")->capture_default_str();
  map->add_option("--seed", mo.seed, "Random seed")->capture_default_str();
  map->add_flag("--png", png, "Write PNG instead of PGM");
  map->add_option("--out", out, "Output path without extension")->required();
  auto* samples = app.add_subcommand("boundary-samples", "Points evenly spaced on a safe set's boundary (CSV x,y)");
  int count = 50000;
  std::string safe_set;
  samples->add_option("--count", count, "Number of points")->capture_default_str();
  samples->add_option("--safe-set", safe_set, "WKT / GeoJSON / map YAML (default: the corridor)");
  samples->add_option("--out", out, "Output CSV file")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    if (samples->parsed()) {
      if (count < 1) throw Error(ExitCode::kUsage, "--count must be >= 1");
      const geometry::SafeSet set =
          safe_set.empty() ? geometry::SafeSet::Corridor() : geometry::SafeSet::ReadFile(safe_set);
      std::string csv;
      char line[64];
      for (const geometry::Point2& p : set.SampleBoundary(count)) {
        std::snprintf(line, sizeof line, "%.17g,%.17g\n", p.x(), p.y());
        csv += line;
      }
      WriteFileAtomically(out, csv);
      std::cerr << "wrote " << out << " (" << count << " boundary points)\n";
    } else if (poly->parsed()) {
      if (vertices < 16) throw Error(ExitCode::kUsage, "--vertices must be >= 16");
      const geometry::SafeSet set =
          geometry::SafeSet::FromPolygons(tools::NoisyCorridor(vertices, amplitude, seed), out);
      WriteFileAtomically(out, set.ToWkt() + "\n");
      std::cerr << "wrote " << out << " (" << vertices << " vertices)\n";
    } else {
      const tools::GreyImage img = tools::MakeBuildingMap(mo);
      const std::string ext = png ? ".png" : ".pgm";
      const std::size_t slash = out.find_last_of('/');
      const std::string name = (slash == std::string::npos ? out : out.substr(slash + 1)) + ext;
      if (png)
        tools::WritePng(out + ext, img);
      else
        tools::WritePgm(out + ext, img);
      tools::WriteMapYaml(out + ".yaml", name, mo.resolution, 0.0, 0.0);
      std::cerr << "wrote " << out << ".yaml and " << name << " (" << img.width << " x " << img.height << " cells)\n";
    }
  } catch (const Error& e) {
    std::cerr << "diffeocert-make-input: " << e.what() << "\n";
    return static_cast<int>(e.code());
  }
  return 0;
}
