#pragma once
/// Errors of beltcore's C++ core.
///
/// Two kinds, kept apart as Drake keeps DRAKE_THROW_UNLESS and DRAKE_DEMAND:
/// - InputError: the user's input breaks a rule. It names the key, the rule and the
///   value received, so the message reads "key: rule (got value)".
/// - BELTCORE_DEMAND: a developer invariant; failing it is a bug, not bad input.

#include <sstream>
#include <stdexcept>
#include <string>

namespace beltcore {

/// Bad user input: a key (dotted path in the model spec or the user configuration),
/// the rule it breaks and the value it had. what() is "key: rule (got value)", or
/// "key: rule" when there is no single value to show.
class InputError : public std::runtime_error {
 public:
  InputError(std::string key, std::string rule, std::string value = "");

  const std::string& key() const { return key_; }
  const std::string& rule() const { return rule_; }
  const std::string& value() const { return value_; }

 private:
  std::string key_;
  std::string rule_;
  std::string value_;
};

/// Formats a number the way error messages and reports show it (up to 6 significant
/// digits, no trailing zeros).
std::string format_number(double value);

namespace internal {
[[noreturn]] void demand_failed(const char* condition, const char* file, int line,
                                const std::string& detail);
}  // namespace internal

}  // namespace beltcore

/// Developer invariant: throws std::logic_error naming the condition and location.
#define BELTCORE_DEMAND(condition, detail)                                           \
  do {                                                                               \
    if (!(condition)) {                                                              \
      ::beltcore::internal::demand_failed(#condition, __FILE__, __LINE__, (detail)); \
    }                                                                                \
  } while (0)
