// Line tokenising and strict number parsing shared by the script and data-file readers.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "physics/precision.hpp"

namespace culsm {

// Where a token came from, for "FILE:LINE: message" errors.
struct Where {
  std::string file;
  long line = 0;
};

// Splits on blanks after removing a '#' comment.
std::vector<std::string> tokenize(std::string_view line);
// The same, as views into `line` written to `out` (no allocation per token: the data-file
// reader's loop over millions of rows).
void tokenize(std::string_view line, std::vector<std::string_view>& out);

// The text after '#' (trimmed), or empty.
std::string comment_of(std::string_view line);

// Strict parsers: the whole token must be a finite number / an integer in range, else InputError
// naming `what` (e.g. "mass").
real parse_real(std::string_view tok, const Where& at, const char* what);
int64_t parse_int(std::string_view tok, const Where& at, const char* what);
[[noreturn]] void fail(const Where& at, const std::string& msg);

}  // namespace culsm
