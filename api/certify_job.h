// `certify` as one call, shared by the CLI and the Python module: a model and
// a property (from a property file, flags or keyword arguments, merged) in, the
// certificate JSON (schema diffeocert.certificate/1) out, with the property
// file's hash, the gates and the figures' data.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/api/property_file.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/reports/certificate_json.h>
#include <diffeocert/src/labelled_data.h>
#include <diffeocert/src/map.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/progress.h>

namespace diffeocert::api {

struct CertifyJob {
  std::string model;  // a .safetensors path, or "shear"
  // Already merged: property file first, then the caller's overrides.
  PropertySpec property;
  std::string property_path, property_sha256;  // recorded in the certificate when set
  // Who gave the property's centre, for options.center_source: "--center-point",
  // "property file examples/c.yaml (center_point)"; empty: the flag's name.
  std::string center_given_by;
  int threads = 0;           // 0: all cores
  bool run_search = true;    // worst-case search: a cheap cross-check when the proof closes its gap
  bool full_search = false;  // the full NLopt/Ipopt search beside the proof
  bool measure_coverage = true;
  bool measure_local_bounds = true;
  bool figures = true;                 // compute figure data (boundary image, trajectories, leak)
  bool compare_gradient_flows = true;  // S9 (verify/gradient_flow.h)
  bool reproducible = false;           // no wall times, no timestamp: byte-identical for the same inputs
  verify::ProgressCallback progress;
  // Notes (a default overridden) and warnings (the safe set beyond the model's
  // training box), one line each, before the proof starts.
  std::function<void(const std::string&)> on_note;
};

struct CertifyOutcome {
  nlohmann::json certificate;
  int exit_code = 2;    // 0 certified, 1 violated, 2 inconclusive (gates included)
  std::string summary;  // one line for stderr: "certified at radius 2.458... (...)"
  // How much of the map X' covers, with what to do below the threshold
  // (reports/coverage_advice.h), also at the end of `summary`; empty without a coverage.
  std::string coverage_line;
};

// Loads the model and the safe set, resolves the normalisation and the centre
// (property, else the model's metadata, else the corridor scenario's), certifies,
// evaluates the gates and returns the certificate. Errors are diffeocert::Error
// with the documented exit codes (bad property values: kUsage or kDataError).
CertifyOutcome RunCertify(const CertifyJob& job);

// Same, with a map the caller already holds (the Python module's Model);
// `model_path` and `model_sha256` are what the certificate records.
CertifyOutcome RunCertify(const CertifyJob& job, const DiffeoMap& map, const std::string& model_sha256);

// RunCertify in two halves around verify::Certify, for work split over
// processes (`certify --shard K/N`, `diffeocert merge`): PrepareCertify loads
// the safe set and the data, resolves the request and describes the inputs
// (and calls job.on_note) exactly as RunCertify does; FinishCertify turns a
// certificate of that request into RunCertify's outcome (certificate JSON,
// skipped properties, figures, gates, --reproducible). RunCertify(job, map,
// sha) is FinishCertify(job, *p, map, verify::Certify(p->request)) with
// p = PrepareCertify(job, map, sha).
struct PreparedCertify {
  explicit PreparedCertify(geometry::SafeSet s) : safe_set(std::move(s)) {}
  PreparedCertify(const PreparedCertify&) = delete;  // the request points into it
  PreparedCertify& operator=(const PreparedCertify&) = delete;
  geometry::SafeSet safe_set;
  std::optional<LabelledData> data;
  verify::CertifyRequest request;    // map, safe set and data point at the caller's map and these fields
  reports::InputDescription inputs;  // what the certificate records about model, safe set, options, data
  bool corridor = false;             // the built-in corridor scenario (its unit, unseen goal)
  double lambda = 1;
  std::string default_center_source;  // "center_point_source" when the centre was defaulted
  nlohmann::json robot;               // "robot": the footprint and the eroded area (null: a point robot)
};
std::unique_ptr<PreparedCertify> PrepareCertify(const CertifyJob& job, const DiffeoMap& map,
                                                const std::string& model_sha256);
CertifyOutcome FinishCertify(const CertifyJob& job, const PreparedCertify& prepared, const DiffeoMap& map,
                             const verify::Certificate& certificate);

// The job as JSON (everything but threads, progress and on_note) and back, for
// the parts of a split run: the merge rebuilds the very job every shard ran.
// CertifyJobFromJson throws Error(kDataError) "<source>: job: <what>".
nlohmann::json CertifyJobToJson(const CertifyJob& job);
CertifyJob CertifyJobFromJson(const nlohmann::json& j, const std::string& source);

// The model's architecture as the certificate and `info` show it.
nlohmann::json ArchitectureJson(const DiffeoMap& map);

// What the model file stores that `certify`, `plan`, `eval` use as defaults
// (src/model_metadata.h): {"normalization": {"scale", "offset"} | null,
// "goal_world": [x, y] | null, "training_box": {"lo", "hi"} | null,
// "safe_set": name | null, "robot_radius": rho | null}. `source` names the
// model in errors.
nlohmann::json ModelDefaultsJson(const DiffeoMap& map, const std::string& source);

// The measured gate (min_coverage, on properties.coverage.value) as a property
// "gate_min_coverage", folded into the verdict: a violated gate makes the
// verdict violated, an inconclusive one turns certified into inconclusive (the
// safety proof's verdict stays in "safety_verdict"). The gates on proved
// constants (max_velocity, max_kappa, min_sigma) are verify::Certify's; this
// ignores them. Reads only the certificate's JSON.
void ApplyGates(const Gates& gates, nlohmann::json* certificate);

}  // namespace diffeocert::api
