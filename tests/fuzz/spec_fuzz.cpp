// libFuzzer target of the model spec reader (spec_from_json_text): any text either reads
// as a spec or is refused with InputError. Anything else escaping (another exception, a
// crash, an ASan or UBSan finding) is a failure, and so is a spec that does not read back
// to itself from its own JSON.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "beltcore/common/error.hpp"
#include "beltcore/spec/model_spec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  beltcore::ModelSpec spec;
  try {
    spec = beltcore::spec_from_json_text(text);
  } catch (const beltcore::InputError& e) {
    if (std::string(e.what()).empty()) std::abort();  // a refusal always says why
    return 0;
  }
  const nlohmann::json json = beltcore::spec_to_json(spec);
  if (beltcore::spec_to_json(beltcore::spec_from_json_text(json.dump())) != json) std::abort();
  return 0;
}
