#include "egotrack/evaluation/scores_json.hpp"

#include <nlohmann/json.hpp>

namespace egotrack {
namespace {

using json = nlohmann::json;

json to_json(const DetectionScores& d) {
  return {{"gt", d.gt},           {"detections", d.detections}, {"tp", d.tp},   {"fp", d.fp},
          {"fn", d.fn},           {"precision", d.precision},   {"recall", d.recall},
          {"f1", d.f1},           {"mean_iou", d.mean_iou}};
}

json to_json(const ObjectScores& s) {
  return {{"n_gt", s.n_gt}, {"n_detections", s.n_detections}, {"n_tp", s.n_tp}, {"n_fn", s.n_fn},
          {"n_fp", s.n_fp}, {"n_partial", s.n_partial},       {"tpr", s.tpr},   {"fnr", s.fnr},
          {"fdr", s.fdr}};
}

json to_json(const MotScores& m) {
  return {{"gt", m.gt},
          {"detections", m.detections},
          {"matches", m.matches},
          {"fp", m.fp},
          {"fn", m.fn},
          {"id_switches", m.id_switches},
          {"fragmentations", m.fragmentations},
          {"gt_ids", m.gt_ids},
          {"track_ids", m.track_ids},
          {"mostly_tracked", m.mostly_tracked},
          {"partially_tracked", m.partially_tracked},
          {"mostly_lost", m.mostly_lost},
          {"mota", m.mota},
          {"motp", m.motp},
          {"idtp", m.idtp},
          {"idfp", m.idfp},
          {"idfn", m.idfn},
          {"idf1", m.idf1},
          {"idp", m.idp},
          {"idr", m.idr}};
}

json to_json(const RegistrationScores& r) {
  json frames = json::array();
  for (const auto& f : r.per_frame) {
    frames.push_back({{"frame", f.frame}, {"ok", f.ok}, {"mean", f.mean}, {"median", f.median}, {"max", f.max}});
  }
  return {{"frames", r.frames}, {"missing", r.missing}, {"not_ok", r.not_ok}, {"mean", r.mean},
          {"median", r.median}, {"max", r.max},         {"per_frame", frames}};
}

}  // namespace

std::string evaluation_json(const EvaluationReport& report, const EvaluationOptions& o, bool per_frame, bool untracked) {
  json out = json::object();
  out["options"] = {{"iou", o.iou}, {"omega_b", o.omega_b}, {"omega_g", o.omega_g}, {"classes", o.classes}};
  out["frames"] = report.frames;
  out["ignored_gt"] = report.ignored_gt;
  out["ignored_results"] = report.ignored_results;
  out["results_outside"] = report.results_outside;
  out["detection"] = to_json(report.detection);
  out["objects"] = to_json(report.objects);
  if (report.mot.computed) {
    out["mot"] = to_json(report.mot);
  } else {
    out["mot"] = nullptr;
    out["mot_note"] = untracked ? "--boxes: detections without ids, MOT metrics skipped"
                                : "some results have id -1, MOT metrics skipped";
  }
  if (per_frame) {
    json rows = json::array();
    for (const auto& f : report.per_frame) {
      rows.push_back({{"frame", f.frame}, {"gt", f.gt}, {"detections", f.detections}, {"tp", f.tp},
                      {"fp", f.fp}, {"fn", f.fn}, {"id_switches", f.id_switches}});
    }
    out["per_frame"] = rows;
  }
  return out.dump();
}

std::string registration_json(const RegistrationScores& scores) { return to_json(scores).dump(); }

}  // namespace egotrack
