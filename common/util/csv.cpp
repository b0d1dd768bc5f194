#include "util/csv.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

namespace ceac::util {

namespace {
std::string trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r\n");
  return s.substr(begin, end - begin + 1);
}
}  // namespace

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) cells.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

std::optional<double> parse_double(const std::string& text) {
  if (text.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(value))
    return std::nullopt;
  return value;
}

std::optional<size_t> CsvTable::find(const std::string& column) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == column) return i;
  return std::nullopt;
}

size_t CsvTable::require(const std::string& column) const {
  if (auto index = find(column)) return *index;
  std::string have;
  for (const auto& h : header) have += (have.empty() ? "" : ",") + h;
  throw CsvError(source + ":1: missing column '" + column + "' (header has: " + have + ")");
}

std::string CsvTable::where(size_t row, size_t column) const {
  return source + ":" + std::to_string(lines.at(row)) + ":" + std::to_string(column + 1);
}

double CsvTable::number(size_t row, size_t column) const {
  const std::string& cell = rows.at(row).at(column);
  if (auto value = parse_double(cell)) return *value;
  throw CsvError(where(row, column) + ": column '" + header.at(column) + "': '" + cell +
                 "' is not a finite number");
}

std::vector<double> CsvTable::numbers(size_t column) const {
  std::vector<double> out;
  out.reserve(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) out.push_back(number(r, column));
  return out;
}

CsvTable parse_csv(const std::string& text, const std::string& source) {
  CsvTable table;
  table.source = source;
  // A UTF-8 byte-order mark (spreadsheets' "CSV UTF-8") is not part of the first column's name:
  // kept, it made "missing column 't'" for a header that prints as 't'.
  const bool bom = text.compare(0, 3, "\xEF\xBB\xBF") == 0;
  std::istringstream in(bom ? text.substr(3) : text);
  std::string line;
  size_t line_no = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    auto cells = split_csv_line(t);
    if (!have_header) {
      table.header = std::move(cells);
      have_header = true;
      continue;
    }
    if (cells.size() != table.header.size())
      throw CsvError(source + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                     " cells, but the header has " + std::to_string(table.header.size()) +
                     " columns");
    table.rows.push_back(std::move(cells));
    table.lines.push_back(line_no);
  }
  if (!have_header) throw CsvError(source + ": empty file (no header row)");
  return table;
}

CsvTable read_csv(const std::string& path) {
  // A directory opens as a stream on Linux and reads as nothing: it would be an "empty file".
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw CsvError(path + ": is a directory, not a CSV file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CsvError(path + ": cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw CsvError(path + ": read failed");
  return parse_csv(text.str(), path);
}

}  // namespace ceac::util
