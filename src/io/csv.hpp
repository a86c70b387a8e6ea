#pragma once
/// @file csv.hpp (private)
/// What the text formats of io/ share: comma-separated fields, numbers parsed strictly, errors
/// that name the file and line ("<file>:<line>: <problem>"), and text files written under a
/// temporary name and renamed into place. One parser, so the readers accept the same numbers
/// and report problems the same way.

#include <filesystem>
#include <fstream>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"

namespace egotrack::csv {

/// `s` without leading spaces and tabs and without trailing spaces, tabs and CR.
[[nodiscard]] std::string_view trim(std::string_view s);

/// The comma-separated fields of `line`, each trimmed (a line without a comma is one field).
[[nodiscard]] std::vector<std::string_view> split(std::string_view line);

/// The finite decimal number `field` holds (trimmed; an optional sign, fraction, exponent), or
/// nullopt when the field is empty, holds anything else, or the value is out of range.
[[nodiscard]] std::optional<double> parse_number(std::string_view field);

/// Opens `path` for reading (binary). Throws InputError "<path>: no such file", "... is a
/// folder, not a file" or "... cannot open file".
[[nodiscard]] std::ifstream open_for_reading(const std::filesystem::path& path);

/// A problem with one line, thrown by a row parser; for_each_line turns it into an InputError
/// naming the file and line.
struct LineError {
  std::string message;
};

/// parse_number, or LineError "<what> '<field>' is not a number".
[[nodiscard]] double to_double(std::string_view field, std::string_view what);
/// A whole number within +-2e9, or LineError "<what> '<field>' is not a number / an integer".
[[nodiscard]] int to_int(std::string_view field, std::string_view what);

/// Calls row(line, number) for each line of `in`, trimmed, with its 1-based number; a
/// LineError thrown by `row` becomes InputError "<path>:<number>: <message>". Throws
/// InputError "<path>: read error" when reading fails.
template <class Row>
void for_each_line(std::istream& in, const std::filesystem::path& path, Row&& row) {
  std::string raw;
  int number = 0;
  while (std::getline(in, raw)) {
    ++number;
    try {
      row(trim(raw), number);
    } catch (const LineError& e) {
      throw InputError(fmt::format("{}:{}: {}", path.string(), number, e.message));
    }
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", path.string()));
}

/// Writes a text file as "<path>.tmp" through body(std::ostream&), then renames it to `path`.
/// Throws InputError "<path>: cannot write <what>" when it cannot be created and
/// "<path>: writing <what> failed" when a write fails.
template <class Body>
void write_text(const std::filesystem::path& path, std::string_view what, Body&& body) {
  auto tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw InputError(fmt::format("{}: cannot write {}", path.string(), what));
    body(static_cast<std::ostream&>(out));
    if (!out) throw InputError(fmt::format("{}: writing {} failed", path.string(), what));
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace egotrack::csv
