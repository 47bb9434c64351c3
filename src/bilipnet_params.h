// The raw parameters of a BiLipNet exactly as users export them from the
// paper's Flax code (see ../shared/docs/bilipnet-reference.md), and their
// safetensors layout. Matrices keep the file's (rows, cols) shape.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include <diffeocert/src/safetensors.h>

namespace diffeocert {

enum class BiLipVariant {
  kLogMuLogTau,  // per layer logmu, logtau: mu = e^logmu, nu = mu e^logtau
  kLogNuTau,     // per layer lognu; nu = e^lognu, mu = nu / tau^(1/depth)
};
const char* VariantName(BiLipVariant v);  // "logmu-logtau" / "lognu-tau"

struct UniLayerParams {
  Eigen::MatrixXd W;  // (n, n)
  double a = 1.0;
  Eigen::VectorXd b;  // (n)
};

struct MonLayerParams {
  Eigen::VectorXd by;  // (n)
  Eigen::MatrixXd Fq;  // (n, sum(units))
  double fq = 1.0;
  std::vector<Eigen::MatrixXd> Fab;  // j: (units[j] + units[j-1], units[j])
  std::vector<double> fab;
  std::vector<Eigen::VectorXd> b;    // j: (units[j])
  double logmu = 0.0, logtau = 0.0;  // variant kLogMuLogTau
  double lognu = 0.0;                // variant kLogNuTau
};

struct BiLipNetParams {
  int dim = 2;
  std::vector<int> units;
  BiLipVariant variant = BiLipVariant::kLogMuLogTau;
  double tau = 0.0;                             // model hyper-parameter of kLogNuTau (metadata "tau")
  std::vector<UniLayerParams> uni;              // depth + 1
  std::vector<MonLayerParams> mon;              // depth
  std::map<std::string, std::string> metadata;  // everything in __metadata__

  int depth() const { return static_cast<int>(mon.size()); }
  int64_t ParameterCount() const;
  // Per-layer bounds (mu_k, nu_k) in double.
  double LayerMu(int k) const;
  double LayerNu(int k) const;

  // Infers depth, units and variant from tensor names and shapes. Names may
  // use '.' or '/', with or without the leading "params" and "BiLipBlock"
  // levels. Throws Error(kDataError) "<source>: tensor <name>: <what>".
  static BiLipNetParams FromTensorFile(const TensorFile& file, const std::string& source);
  // Throws Error(kDataError) "<source>: tensor <name>: ..." for a name no
  // BiLipNet file holds ([params.][BiLipBlock.](uni_k|mon_k).<param>, with a
  // parameter of that kind of layer); run on the header, before the data is read.
  static void CheckTensorName(const std::string& name, const std::string& source);
  // The users' layout: "params.BiLipBlock.<layer>.<name>", F32 by default.
  TensorFile ToTensorFile() const;
};

}  // namespace diffeocert
