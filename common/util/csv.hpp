#pragma once
// Minimal CSV (comma-separated, header row, no quoting) with errors that name file, line and
// column: what a researcher needs to fix a broken recording.
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ceac::util {

class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CsvTable {
  std::string source;                          ///< file name, for messages
  std::vector<std::string> header;             ///< column names, trimmed
  std::vector<std::vector<std::string>> rows;  ///< cells, trimmed; same width as the header
  std::vector<size_t> lines;                   ///< 1-based file line of each row

  std::optional<size_t> find(const std::string& column) const;
  /// Index of `column`; throws CsvError "<file>:1: missing column '<column>'".
  size_t require(const std::string& column) const;
  /// Cell as a finite double; throws CsvError "<file>:<line>:<col>: column '<name>': ...".
  double number(size_t row, size_t column) const;
  /// A whole numeric column.
  std::vector<double> numbers(size_t column) const;
  /// "<file>:<line>:<col>" of a cell, for messages from callers.
  std::string where(size_t row, size_t column) const;
};

/// Reads a CSV file. Throws CsvError on a missing file, empty file, or a row whose width differs
/// from the header. Blank lines and lines starting with '#' are skipped.
CsvTable read_csv(const std::string& path);
CsvTable parse_csv(const std::string& text, const std::string& source);

/// Splits one line at commas, trimming blanks around cells.
std::vector<std::string> split_csv_line(const std::string& line);

/// Strict number parse (whole cell, finite); nullopt otherwise.
std::optional<double> parse_double(const std::string& text);

}  // namespace ceac::util
