// diffeocert info | eval | inverse: the map on its own.
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>

#include "cli/cli_support.h"
#include <diffeocert/api/certify_job.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/points_io.h>

namespace diffeocert::cli {

nlohmann::json ArchitectureJson(const DiffeoMap& map) { return api::ArchitectureJson(map); }

Command AddInfoCommand(CLI::App& root) {
  auto* app = root.add_subcommand("info", "Architecture and structural bi-Lipschitz bounds of a model");
  auto model = std::make_shared<std::string>();
  auto json = std::make_shared<std::string>();
  app->add_option("--model", *model, "BiLipNet .safetensors file, or 'shear'")->required();
  app->add_option("--json", *json, "Write the result as JSON to this file");
  return {app, [=]() {
            CheckOutputsAreNotInputs({{"--model", *model}}, {{"--json", *json}});
            const auto map = LoadMap(*model);
            nlohmann::json j = ArchitectureJson(*map);
            j["model"] = *model;
            // What certify / plan / eval take from the model when not told otherwise.
            j["stored"] = api::ModelDefaultsJson(*map, *model);
            if (json->empty()) {
              std::cout << "model       " << *model << "\n"
                        << "kind        " << j["kind"].get<std::string>() << "\n";
              if (j["depth"].get<int>() > 0)
                std::cout << "depth       " << j["depth"] << "\n"
                          << "units       " << j["units"].dump() << "\n"
                          << "variant     " << j["variant"].get<std::string>() << "\n"
                          << "parameters  " << j["parameters"] << "\n";
              std::cout << "mu_g        " << j["structural_mu"].dump() << "\n"
                        << "nu_g        " << j["structural_nu"].dump() << "\n";
              const nlohmann::json& s = j["stored"];
              auto pair = [](const nlohmann::json& v) {
                return "(" + FormatDouble(v[0].get<double>()) + ", " + FormatDouble(v[1].get<double>()) + ")";
              };
              const std::string none = "not stored";
              std::cout << "coordinates "
                        << (s["normalization"].is_null()
                                ? none + " (world = model coordinates unless --input-scale/--input-offset)"
                                : "x_model = " + pair(s["normalization"]["scale"]) + " * x_world + " +
                                      pair(s["normalization"]["offset"]))
                        << "\n"
                        << "goal_world  "
                        << (s["goal_world"].is_null() ? none + " (certify needs --center-point)"
                                                      : pair(s["goal_world"]) + " (certify's default centre point)")
                        << "\n"
                        << "train box   "
                        << (s["training_box"].is_null()
                                ? none
                                : "[" + FormatDouble(s["training_box"]["lo"][0].get<double>()) + ", " +
                                      FormatDouble(s["training_box"]["hi"][0].get<double>()) + "] x [" +
                                      FormatDouble(s["training_box"]["lo"][1].get<double>()) + ", " +
                                      FormatDouble(s["training_box"]["hi"][1].get<double>()) + "]")
                        << "\n"
                        << "safe set    " << (s["safe_set"].is_null() ? none : s["safe_set"].get<std::string>()) << "\n"
                        << "robot       "
                        << (s["robot_radius"].is_null()
                                ? none + " (a point robot; certify --robot-radius RHO erodes the map)"
                                : "disk of radius " + FormatDouble(s["robot_radius"].get<double>()) +
                                      " (certify's default --robot-radius)")
                        << "\n";
              std::cout << "sphere world ";
              if (s["sphere_world"].is_null()) {
                std::cout << none << " (the single ball; train --sphere-world maps each hole into a disk)\n";
              } else {
                const nlohmann::json& disks = s["sphere_world"]["disks"];
                std::cout << disks.size() << " disk(s), certify's default --sphere-world:";
                for (const auto& d : disks)
                  std::cout << " hole at " << pair(d["hole_world"]) << " -> B(" << pair(d["center"]) << ", "
                            << FormatDouble(d["radius"].get<double>()) << ");";
                std::cout << "\n";
              }
            } else {
              WriteJson(j, *json);
            }
            return 0;
          }};
}

Command AddEvalCommand(CLI::App& root) {
  auto* app = root.add_subcommand("eval", "Evaluate g (and its Jacobian) at points");
  struct Flags {
    std::string model, points, json;
    bool no_jacobian = false;
    NormalizationFlags normalization;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--model", f->model, "BiLipNet .safetensors file, or 'shear'")->required();
  app->add_option("--points", f->points,
                  "World points (the model's normalisation from its metadata, or --input-scale/--input-offset): "
                  "JSON {\"points\": [[x,y],...]}, CSV x,y rows, or - for stdin")
      ->required();
  app->add_option("--json", f->json, "Output file (default: stdout)");
  app->add_flag("--no-jacobian", f->no_jacobian, "Compute g only (fast path for large batches)");
  f->normalization.Add(app);
  return {app, [=]() {
            CheckOutputsAreNotInputs({{"--model", f->model}, {"--points", f->points}}, {{"--json", f->json}});
            const auto map = LoadMap(f->model);
            const ResolvedNormalization resolved = ResolveModelNormalization(f->normalization, *map, f->model);
            const Normalization& norm = resolved.normalization;
            const PointBatch x = norm.ToModel(ReadPoints(f->points, map->dim()));
            PointBatch y;
            Eigen::MatrixXd J;
            if (f->no_jacobian)
              map->Evaluate(x, &y);
            else
              map->EvaluateWithJacobian(x, &y, &J);
            nlohmann::json out;
            out["normalization"] = NormalizationJson(resolved);
            out["points_model"] = PointsToJson(x);
            out["g"] = PointsToJson(y);
            if (!f->no_jacobian) {
              const int n = map->dim();
              nlohmann::json jac = nlohmann::json::array();
              for (Eigen::Index i = 0; i < x.cols(); ++i) {
                nlohmann::json rows = nlohmann::json::array();
                for (int r = 0; r < n; ++r) {
                  nlohmann::json row = nlohmann::json::array();
                  for (int c = 0; c < n; ++c) row.push_back(J(r + n * c, i));
                  rows.push_back(row);
                }
                jac.push_back(rows);
              }
              out["jacobian"] = jac;
            }
            WriteJson(out, f->json);
            return 0;
          }};
}

Command AddInverseCommand(CLI::App& root) {
  auto* app = root.add_subcommand("inverse", "Solve g(x) = z for points z");
  struct Flags {
    std::string model, points, json;
    InverseOptions options;
    NormalizationFlags normalization;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--model", f->model, "BiLipNet .safetensors file, or 'shear'")->required();
  app->add_option("--points", f->points, "z points: JSON, CSV, or - for stdin")->required();
  app->add_option("--json", f->json, "Output file (default: stdout)");
  app->add_option("--splitting-iterations", f->options.splitting_iterations,
                  "Davis-Yin splitting iterations per layer (warm start)")
      ->capture_default_str();
  app->add_option("--newton-iterations", f->options.newton_iterations, "Newton iterations of the exact finish")
      ->capture_default_str();
  f->normalization.Add(app);
  return {app, [=]() {
            CheckOutputsAreNotInputs({{"--model", f->model}, {"--points", f->points}}, {{"--json", f->json}});
            if (f->options.splitting_iterations < 0 || f->options.newton_iterations < 0)
              ThrowUsageError("inverse: --splitting-iterations and --newton-iterations must be >= 0");
            const auto map = LoadMap(f->model);
            const ResolvedNormalization resolved = ResolveModelNormalization(f->normalization, *map, f->model);
            const Normalization& norm = resolved.normalization;
            const PointBatch z = ReadPoints(f->points, map->dim());
            InverseStats stats;
            const PointBatch x = map->Inverse(z, f->options, &stats);
            PointBatch gx;
            map->Evaluate(x, &gx);
            // A NaN residual (an overflow on the way) is never converged: the
            // library counts it, and so does this loop, should it not.
            nlohmann::json residual = nlohmann::json::array();
            int64_t non_finite = 0;
            for (Eigen::Index i = 0; i < z.cols(); ++i) {
              const double r = (gx.col(i) - z.col(i)).norm();
              const bool finite = std::isfinite(r) && x.col(i).allFinite();
              non_finite += !finite;
              residual.push_back(finite ? nlohmann::json(r) : nlohmann::json(nullptr));
            }
            const int64_t unconverged = std::max(stats.unconverged, non_finite);
            const double worst = non_finite > 0 ? std::numeric_limits<double>::infinity() : stats.max_relative_residual;
            nlohmann::json out;
            out["normalization"] = NormalizationJson(resolved);
            out["x"] = PointsToJson(x);
            if (!norm.is_identity()) out["x_world"] = PointsToJson(norm.ToWorld(x));
            out["residual"] = residual;
            out["stats"] = {
                {"points", stats.points},
                {"splitting_iterations_per_point", stats.splitting_iterations},
                {"mean_newton_iterations_per_layer", stats.mean_newton_iterations},
                {"unconverged", unconverged},
                {"max_relative_residual", std::isfinite(worst) ? nlohmann::json(worst) : nlohmann::json(nullptr)},
                {"seconds", stats.seconds}};
            WriteJson(out, f->json);
            if (unconverged > 0)
              std::cerr << "diffeocert inverse: " << unconverged << " of " << z.cols()
                        << " point(s) did not converge (residual above tolerance or not finite; null in the JSON)\n";
            return unconverged == 0 ? 0 : 2;
          }};
}

}  // namespace diffeocert::cli
