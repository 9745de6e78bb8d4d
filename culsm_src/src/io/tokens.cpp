#include "io/tokens.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

#include "io/errors.hpp"

namespace culsm {

void tokenize(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  const auto hash = line.find('#');
  if (hash != std::string_view::npos) line = line.substr(0, hash);
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
}

std::vector<std::string> tokenize(std::string_view line) {
  std::vector<std::string_view> views;
  tokenize(line, views);
  return {views.begin(), views.end()};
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

namespace {

// strtod and strtoll accept one leading '+', std::from_chars does not: drop it (a second sign
// stays, so "+-1" and "++1" are still refused).
std::string_view without_plus(std::string_view tok) {
  if (tok.size() > 1 && tok.front() == '+' && tok[1] != '-' && tok[1] != '+') tok.remove_prefix(1);
  return tok;
}

}  // namespace

// std::from_chars: locale-free and correctly rounded like strtod, without a NUL-terminated copy.
// strtod's other spellings are kept: a leading '+', and "inf"/"nan", refused as not finite.
real parse_real(std::string_view tok, const Where& at, const char* what) {
  const std::string_view digits = without_plus(tok);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
  if (ec == std::errc::invalid_argument || end != digits.data() + digits.size())
    fail(at, std::string(what) + " '" + std::string(tok) + "' is not a number");
  if (ec == std::errc::result_out_of_range || !std::isfinite(v))
    fail(at, std::string(what) + " '" + std::string(tok) + "' is not a finite number");
  return v;
}

int64_t parse_int(std::string_view tok, const Where& at, const char* what) {
  const std::string_view digits = without_plus(tok);
  long long v = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v, 10);
  if (ec == std::errc::invalid_argument || end != digits.data() + digits.size())
    fail(at, std::string(what) + " '" + std::string(tok) + "' is not an integer");
  if (ec == std::errc::result_out_of_range) fail(at, std::string(what) + " '" + std::string(tok) + "' is out of range");
  return v;
}

}  // namespace culsm
