#include "semesh/util/number_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace semesh {
namespace {

constexpr int kMaxFastPrecision = 9;  // the digits fit a 32-bit integer below 10^9

constexpr double kPow10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13};
/// 10^e for e in [-6, 9], to estimate a value's decimal exponent (inexact below 1: the
/// estimate is checked by the digits it gives).
constexpr double kPow10From6[] = {1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
constexpr std::uint32_t kPow10Int[] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000, 1000000000};

/// The `precision` significant digits of |v| rounded to nearest, and the decimal exponent
/// of the rounded value, when `%g` writes it without an exponent (-4 <= exponent <
/// precision). False where that is not sure: |v| * 10^k is one rounding away from the
/// exact product (relative error 2^-53, under 2e-7 for products below 10^9), so the
/// rounded digits are those of the exact value unless the product lies within 1e-6 of a
/// half; those values (and every one written with an exponent) take the exact path.
bool fixedDigits(double a, int precision, std::uint32_t& digits, int& exponent) {
  if (!(a >= 5e-5) || !(a < 1e9)) return false;
  // floor(log10 a) from the binary exponent (log10 2 ~ 1233 / 4096), then one comparison.
  std::uint64_t bits = 0;
  std::memcpy(&bits, &a, sizeof bits);
  const int binary_exponent = static_cast<int>((bits >> 52) & 0x7ff) - 1023;  // a in [2^b, 2^(b+1)): a is normal here
  int e = (binary_exponent * 1233) >> 12;
  if (e + 1 <= 9 && a >= kPow10From6[e + 1 + 6]) ++e;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const int shift = precision - 1 - e;
    if (shift < 0 || shift > 13) return false;
    const double scaled = a * kPow10[shift];
    const double whole = std::floor(scaled);
    const double fraction = scaled - whole;
    if (std::fabs(fraction - 0.5) < 1e-6) return false;
    const std::uint64_t n = static_cast<std::uint64_t>(whole) + (fraction > 0.5 ? 1 : 0);
    if (n >= kPow10Int[precision]) {  // the estimate was low, or rounding carried into a new digit
      ++e;
      continue;
    }
    if (n < kPow10Int[precision - 1]) {  // the estimate was high
      --e;
      continue;
    }
    if (e < -4 || e >= precision) return false;
    digits = static_cast<std::uint32_t>(n);
    exponent = e;
    return true;
  }
  return false;
}

void appendExact(std::string& out, double v, int precision) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, precision);
  out.append(buf, static_cast<std::size_t>(r.ptr - buf));
}

}  // namespace

void appendGeneral(std::string& out, double v, int precision) {
  if (precision < 1) precision = 1;
  if (precision > kMaxFastPrecision) return appendExact(out, v, precision);
  if (v == 0) {
    out += std::signbit(v) ? "-0" : "0";
    return;
  }
  std::uint32_t digits = 0;
  int exponent = 0;
  if (!fixedDigits(std::fabs(v), precision, digits, exponent)) return appendExact(out, v, precision);

  char text[kMaxFastPrecision + 1];
  int filled = precision;
  while (filled >= 2) {  // two digits at a time
    const std::uint32_t pair = digits % 100;
    digits /= 100;
    text[--filled] = static_cast<char>('0' + pair % 10);
    text[--filled] = static_cast<char>('0' + pair / 10);
  }
  if (filled == 1) text[0] = static_cast<char>('0' + digits);
  int last = precision;  // %g drops the fraction's trailing zeros
  const int integer_digits = exponent >= 0 ? exponent + 1 : 0;
  while (last > integer_digits && text[last - 1] == '0') --last;

  char buf[32];
  char* p = buf;
  if (v < 0) *p++ = '-';
  if (exponent >= 0) {
    for (int i = 0; i < integer_digits; ++i) *p++ = text[i];
    if (last > integer_digits) {
      *p++ = '.';
      for (int i = integer_digits; i < last; ++i) *p++ = text[i];
    }
  } else {
    *p++ = '0';
    *p++ = '.';
    for (int i = 0; i < -exponent - 1; ++i) *p++ = '0';
    for (int i = 0; i < last; ++i) *p++ = text[i];
  }
  out.append(buf, static_cast<std::size_t>(p - buf));
}

}  // namespace semesh
