#include "io/tokens.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "io/errors.hpp"

namespace culsm {

std::vector<std::string> tokenize(std::string_view line) {
  const auto hash = line.find('#');
  if (hash != std::string_view::npos) line = line.substr(0, hash);
  std::vector<std::string> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.emplace_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string comment_of(std::string_view line) {
  const auto hash = line.find('#');
  if (hash == std::string_view::npos) return {};
  auto c = line.substr(hash + 1);
  while (!c.empty() && (c.front() == ' ' || c.front() == '\t')) c.remove_prefix(1);
  while (!c.empty() && (c.back() == ' ' || c.back() == '\t' || c.back() == '\r')) c.remove_suffix(1);
  return std::string(c);
}

void fail(const Where& at, const std::string& msg) { throw InputError(at.file, at.line, msg); }

real parse_real(const std::string& tok, const Where& at, const char* what) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(tok.c_str(), &end);
  if (end == tok.c_str() || *end != '\0') fail(at, std::string(what) + " '" + tok + "' is not a number");
  if (!std::isfinite(v) || errno == ERANGE)
    fail(at, std::string(what) + " '" + tok + "' is not a finite number");
  return v;
}

int64_t parse_int(const std::string& tok, const Where& at, const char* what) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(tok.c_str(), &end, 10);
  if (end == tok.c_str() || *end != '\0') fail(at, std::string(what) + " '" + tok + "' is not an integer");
  if (errno == ERANGE) fail(at, std::string(what) + " '" + tok + "' is out of range");
  return v;
}

}  // namespace culsm
