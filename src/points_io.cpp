#include <diffeocert/src/points_io.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/safetensors.h>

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

std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ls(line);
  std::string cell;
  while (std::getline(ls, cell, ',')) cells.push_back(Trim(cell));
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

// A column name such as x, y, x_world, "z1": a letter or '_' first, then
// letters, digits, '_' or '.', optionally in double quotes. Numbers are not
// names (so "nan" or "inf" never make a header).
bool IsColumnName(std::string cell) {
  if (cell.size() >= 2 && cell.front() == '"' && cell.back() == '"') cell = cell.substr(1, cell.size() - 2);
  if (cell.empty() || !(std::isalpha(static_cast<unsigned char>(cell[0])) || cell[0] == '_')) return false;
  for (char c : cell)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.')) return false;
  double ignored;
  return ParseDouble(cell, &ignored) == NumberStatus::kNotANumber;
}

std::string Quoted(const std::string& line) {
  return "\"" + (line.size() > 60 ? line.substr(0, 57) + "..." : line) + "\"";
}

// Rows "x,y" (dim numbers each). Only the first row may be a header, and
// only a recognisable one (dim column names such as x,y); any other row that
// is not dim numbers is an error naming its line: the result has exactly one
// point per data row.
PointBatch ParseCsvPoints(const std::string& text, const std::string& source, int dim) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool first = true;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> cells = SplitCells(t);
    const std::string where = source + ": line " + std::to_string(line_no);
    const bool header_row =
        first && static_cast<int>(cells.size()) == dim && std::all_of(cells.begin(), cells.end(), IsColumnName);
    first = false;
    if (header_row) continue;
    std::vector<double> row;
    for (const std::string& cell : cells) {
      double v = 0;
      const NumberStatus status = ParseDouble(cell, &v);
      if (status == NumberStatus::kOutOfRange)
        ThrowDataError(where + ": \"" + cell + "\" is beyond the range of double precision");
      if (status != NumberStatus::kOk)
        ThrowDataError(where + ": expected " + std::to_string(dim) + " comma-separated numbers, got " + Quoted(t));
      if (!std::isfinite(v)) ThrowDataError(where + ": non-finite coordinate \"" + cell + "\"");
      row.push_back(v);
    }
    if (static_cast<int>(row.size()) != dim)
      ThrowDataError(where + ": expected " + std::to_string(dim) + " columns, got " + std::to_string(row.size()));
    rows.push_back(row);
  }
  if (rows.empty()) ThrowDataError(source + ": no points (only a header, blank lines or comments)");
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
  if (path == "-") return ParsePoints(ReadStdin(), "<stdin>", dim);
  return ParsePoints(ReadFileToString(path), path, dim);
}

}  // namespace diffeocert
