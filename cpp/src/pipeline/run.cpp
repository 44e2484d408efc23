#include "beltcore/pipeline/run.hpp"

namespace beltcore {

RunResult run(const ModelSpec& spec, const RunHooks& hooks) {
  RunResult out;
  out.model = assemble(spec);
  check_sampling(*out.model);
  if (hooks.assembled) hooks.assembled(*out.model, span_lines(*out.model));
  out.result = simulate(*out.model, hooks.progress, hooks.interrupted);
  out.spans = sample_spans(*out.model, out.result);
  return out;
}

}  // namespace beltcore
