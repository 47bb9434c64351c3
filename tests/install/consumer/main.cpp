// Uses the installed library as a C++ user would: evaluate a test vector's
// model at its points against the expected outputs, then certify it on the
// corridor with a property given as text. Exit 0 when everything matches.
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include <diffeocert/api/certify_job.h>
#include <diffeocert/api/property_file.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/version.h>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: consumer MODEL.safetensors EXPECTED.json\n";
    return 64;
  }
  try {
    const auto map = diffeocert::LoadMap(argv[1]);
    std::ifstream in(argv[2]);
    const nlohmann::json expected = nlohmann::json::parse(in);
    double worst = 0;
    for (std::size_t i = 0; i < expected["points"].size(); ++i) {
      const Eigen::Vector2d x(expected["points"][i][0].get<double>(), expected["points"][i][1].get<double>());
      const Eigen::VectorXd g = map->Evaluate(Eigen::VectorXd(x));
      for (int r = 0; r < 2; ++r) {
        const double want = expected["g"][i][r].get<double>();
        worst = std::max(worst, std::fabs(g(r) - want) / std::max(1.0, std::fabs(want)));
      }
    }
    diffeocert::api::CertifyJob job;
    job.model = argv[1];
    job.property =
        diffeocert::api::ParsePropertySpec("safe_set: {scenario: corridor}\ncenter_point: [0, 6]\n", "inline", "");
    job.run_search = false;
    job.measure_coverage = false;
    job.measure_local_bounds = false;
    job.figures = false;
    const auto out = diffeocert::api::RunCertify(job);
    const double lo = out.certificate["properties"]["boundary_clearance"]["lower_bound"];
    std::cout << "diffeocert " << DIFFEOCERT_VERSION << ": max relative error " << worst << ", " << out.summary << "\n";
    return worst < 1e-9 && lo > 0 && out.certificate["schema"] == "diffeocert.certificate/1" ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "consumer: " << e.what() << "\n";
    return 70;
  }
}
