#include "beltcore/common/error.hpp"

#include <cmath>
#include <cstdio>

namespace beltcore {

namespace {
std::string compose(const std::string& key, const std::string& rule, const std::string& value) {
  std::string text = key.empty() ? rule : key + ": " + rule;
  if (!value.empty()) text += " (got " + value + ")";
  return text;
}
}  // namespace

InputError::InputError(std::string key, std::string rule, std::string value)
    : std::runtime_error(compose(key, rule, value)),
      key_(std::move(key)),
      rule_(std::move(rule)),
      value_(std::move(value)) {}

std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

namespace internal {
void demand_failed(const char* condition, const char* file, int line, const std::string& detail) {
  std::ostringstream message;
  message << "internal error (please report): " << condition << " failed at " << file << ":"
          << line;
  if (!detail.empty()) message << ": " << detail;
  throw std::logic_error(message.str());
}
}  // namespace internal

}  // namespace beltcore
