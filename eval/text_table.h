// Helpers for the plain-text result tables of the evaluation pipelines (their to_text forms).
#pragma once

#include <cstddef>
#include <string>

namespace unislam::eval {

// Fixed-point with `decimals` digits; non-finite values print as "n/a", never "nan".
std::string table_number(double v, int decimals = 3);
// `s` padded with spaces on the right to `width` characters (unchanged when longer).
std::string pad_right(const std::string& s, size_t width);
// printf-style formatting appended to `out`.
void appendf(std::string* out, const char* format, ...) __attribute__((format(printf, 2, 3)));

}  // namespace unislam::eval
