#pragma once
// Scores as JSON, one shape for `egotrack eval --json` and the Python module's
// egotrack.evaluate(), so both return the same numbers under the same names.

#include <nlohmann/json.hpp>

#include "egotrack/evaluation/metrics.hpp"

namespace egotrack::cli {

[[nodiscard]] nlohmann::json to_json(const DetectionScores& d);
[[nodiscard]] nlohmann::json to_json(const ObjectScores& s);
[[nodiscard]] nlohmann::json to_json(const MotScores& m);
[[nodiscard]] nlohmann::json to_json(const RegistrationScores& r);

/// Every number of `report`: options, frames, ignore counts, detection, objects, mot (null
/// with a note when the results are untracked), and per_frame when asked.
[[nodiscard]] nlohmann::json evaluation_to_json(const EvaluationReport& report, const EvaluationOptions& options,
                                                bool per_frame, bool untracked);

}  // namespace egotrack::cli
