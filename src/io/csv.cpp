#include "io/csv.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

namespace egotrack::csv {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

std::optional<double> parse_number(std::string_view field) {
  std::string_view s = trim(field);
  // std::from_chars takes no '+'; a leading one is allowed (as strtod, which the IMU log
  // reader used, did).
  if (s.size() > 1 && s.front() == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  double v = 0;
  const auto* end = s.data() + s.size();
  const auto [p, ec] = std::from_chars(s.data(), end, v);
  if (s.empty() || ec != std::errc{} || p != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::ifstream open_for_reading(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(fmt::format("{}: no such file", path.string()));
  if (std::filesystem::is_directory(path, ec)) throw InputError(fmt::format("{}: is a folder, not a file", path.string()));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open file", path.string()));
  // A UTF-8 byte-order mark (spreadsheets on Windows write one) is not part of the first row.
  char bom[3] = {};
  in.read(bom, 3);
  if (!(in.gcount() == 3 && bom[0] == '\xEF' && bom[1] == '\xBB' && bom[2] == '\xBF')) {
    in.clear();
    in.seekg(0);
  }
  return in;
}

double to_double(std::string_view field, std::string_view what) {
  const auto v = parse_number(field);
  if (!v) throw LineError{fmt::format("{} '{}' is not a number", what, field)};
  return *v;
}

int to_int(std::string_view field, std::string_view what) {
  const double v = to_double(field, what);
  if (v != std::floor(v) || std::abs(v) > 2e9) throw LineError{fmt::format("{} '{}' is not an integer", what, field)};
  return static_cast<int>(v);
}

}  // namespace egotrack::csv
