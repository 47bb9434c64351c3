#include "src/points_io.h"

#include <cmath>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "src/error.h"
#include "src/safetensors.h"

namespace diffeocert {

namespace {

PointBatch FromRows(const std::vector<std::vector<double>>& rows, int dim) {
  PointBatch p(dim, static_cast<Eigen::Index>(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i)
    for (int d = 0; d < dim; ++d) p(d, static_cast<Eigen::Index>(i)) = rows[i][d];
  return p;
}

PointBatch ParseJsonPoints(const std::string& text, const std::string& source, int dim) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    ThrowDataError(source + ": not valid JSON (" + std::string(e.what()).substr(0, 100) + ")");
  }
  const nlohmann::json* list = &j;
  if (j.is_object()) {
    if (!j.contains("points")) ThrowDataError(source + ": JSON object has no key \"points\"");
    list = &j["points"];
  }
  if (!list->is_array()) ThrowDataError(source + ": \"points\" is not an array");
  std::vector<std::vector<double>> rows;
  for (size_t i = 0; i < list->size(); ++i) {
    const auto& p = (*list)[i];
    const std::string where = source + ": points[" + std::to_string(i) + "]";
    if (!p.is_array() || static_cast<int>(p.size()) != dim)
      ThrowDataError(where + ": expected an array of " + std::to_string(dim) + " numbers");
    std::vector<double> row;
    for (const auto& v : p) {
      if (!v.is_number()) ThrowDataError(where + ": not a number");
      row.push_back(v.get<double>());
      if (!std::isfinite(row.back())) ThrowDataError(where + ": non-finite coordinate");
    }
    rows.push_back(row);
  }
  return FromRows(rows, dim);
}

PointBatch ParseCsvPoints(const std::string& text, const std::string& source, int dim) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[0] == '#') continue;
    std::vector<double> row;
    std::stringstream ls(line);
    std::string cell;
    bool numeric = true;
    while (std::getline(ls, cell, ',')) {
      try {
        size_t used = 0;
        row.push_back(std::stod(cell, &used));
        while (used < cell.size() && std::isspace(static_cast<unsigned char>(cell[used]))) ++used;
        if (used != cell.size()) numeric = false;
      } catch (const std::exception&) {
        numeric = false;
      }
    }
    const std::string where = source + ": line " + std::to_string(line_no);
    if (!numeric) {
      if (rows.empty() && line_no == 1) continue;  // header line
      ThrowDataError(where + ": not a row of numbers");
    }
    if (static_cast<int>(row.size()) < dim)
      ThrowDataError(where + ": expected " + std::to_string(dim) + " columns, got " + std::to_string(row.size()));
    row.resize(dim);
    for (double v : row)
      if (!std::isfinite(v)) ThrowDataError(where + ": non-finite coordinate");
    rows.push_back(row);
  }
  return FromRows(rows, dim);
}

}  // namespace

PointBatch ParsePoints(const std::string& text, const std::string& source, int dim) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) ThrowDataError(source + ": no points (empty input)");
  if (text[first] == '{' || text[first] == '[') return ParseJsonPoints(text, source, dim);
  return ParseCsvPoints(text, source, dim);
}

PointBatch ReadPoints(const std::string& path, int dim) {
  if (path == "-") {
    std::string text((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
    return ParsePoints(text, "<stdin>", dim);
  }
  return ParsePoints(ReadFileToString(path), path, dim);
}

}  // namespace diffeocert
