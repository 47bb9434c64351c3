// Partial certificates (`certify --shard K/N`, schema
// "diffeocert.partial-certificate/1") and their merge (`diffeocert merge`).
//
// A part holds one shard's share of the gate (verify/certificate_parts.h)
// with every number the merge needs, doubles written so they read back
// exactly (17 significant digits; +infinity as the string "inf"), plus the
// request and the inputs it was made from. The merge accepts the parts only if
// they are one split of one request: the same schema, tool version, request
// (model and safe-set SHA-256, normalisation, centre, radius, options) and
// inputs, shard counts equal, every shard 1..N present exactly once.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <diffeocert/reports/certificate_json.h>
#include <diffeocert/verify/certificate_parts.h>

namespace diffeocert::reports {

inline constexpr const char* kPartialCertificateSchema = "diffeocert.partial-certificate/1";

// `request`: what must agree between the parts (the request, resolved), and
// `job`: what it was resolved from (api::CertifyJobToJson), from which the
// merge rebuilds it; free-form JSON, each compared as a whole.
nlohmann::json PartToJson(const verify::CertificatePart& part, const InputDescription& inputs,
                          const nlohmann::json& request, const nlohmann::json& job);

struct ParsedPart {
  std::string source;  // file name, for messages
  verify::CertificatePart part;
  InputDescription inputs;
  nlohmann::json request;
  nlohmann::json job;
};
// Throws Error(kDataError) "<source>: <field>: <what>" for a malformed part.
ParsedPart PartFromJson(const nlohmann::json& j, const std::string& source);

// Sorts the parts by shard and checks that they are one split of one request;
// throws Error(kDataError) naming the file(s) at fault: another schema, tool
// version, model, safe set or request; shard counts that differ; a shard given
// twice (overlap) or missing.
std::vector<ParsedPart> CheckOneSplit(std::vector<ParsedPart> parts);

// The first field ("center", "clearance.sweep.pass1.lower", ...) in which a
// part the merge recomputed from the model and the job differs from the part
// read from the file, both as PartToJson writes them (shard, centre, centre
// check, clearance; timings and tiles apart); "" when they agree.
std::string FirstDifferenceFromRecomputed(const ParsedPart& parsed, const verify::CertificatePart& recomputed);

}  // namespace diffeocert::reports
