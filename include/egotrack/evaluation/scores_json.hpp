#pragma once
// Scores as JSON text, one shape for `egotrack eval --json` and the Python module's
// egotrack.evaluate(), so both return the same numbers under the same names. JSON is
// returned as text so that no JSON library appears in the public headers.

#include <string>

#include "egotrack/evaluation/metrics.hpp"

namespace egotrack {

/// Every number of an evaluation as one JSON object: options, frames, ignore counts,
/// detection, objects, mot (null with a note when the results are untracked or some ids are
/// -1), and per_frame rows when `per_frame` is set. `untracked` says the results were scored
/// as detections without identities (the note then says so).
[[nodiscard]] std::string evaluation_json(const EvaluationReport& report, const EvaluationOptions& options,
                                          bool per_frame, bool untracked);

/// Registration scores as one JSON object: frames, missing, not_ok, mean / median / max grid
/// error and one row per frame.
[[nodiscard]] std::string registration_json(const RegistrationScores& scores);

}  // namespace egotrack
