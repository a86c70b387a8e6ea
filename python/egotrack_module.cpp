// The Python module `egotrack`: the Tracker, its configuration, frame sequences, scoring and
// the overlay renderer, with NumPy arrays in and out (docs/python.md).
//
// pybind11 (Debian's 2.10) has no cv::Mat caster: frames come in as NumPy arrays whose buffer
// is wrapped in a cv::Mat header without copying, after their dtype, shape and layout are
// checked; images go out as arrays that share the cv::Mat's buffer (a capsule keeps it alive).
// The configuration object is built from config_keys(), so a key added to a stage appears
// here with no binding code.
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "egotrack/evaluation/scores_json.hpp"
#include "egotrack/io/dataset_layout.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/tracker.hpp"
#include "egotrack/video/render.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace egotrack;

namespace {

// ---------------------------------------------------------------- arrays <-> cv::Mat

/// An array sharing `m`'s buffer (no copy): a capsule holds a cv::Mat header, so the buffer
/// lives as long as the array.
py::array to_array(const cv::Mat& m) {
  if (m.empty()) return py::array_t<std::uint8_t>(std::vector<py::ssize_t>{0, 0});
  auto* keep = new cv::Mat(m);
  py::capsule owner(keep, [](void* p) { delete static_cast<cv::Mat*>(p); });
  std::vector<py::ssize_t> shape{m.rows, m.cols};
  std::vector<py::ssize_t> strides{static_cast<py::ssize_t>(m.step[0]), static_cast<py::ssize_t>(m.elemSize())};
  if (m.channels() > 1) {
    shape.push_back(m.channels());
    strides.push_back(static_cast<py::ssize_t>(m.elemSize1()));
  }
  py::dtype dtype = m.depth() == CV_8U ? py::dtype::of<std::uint8_t>() : m.depth() == CV_32F ? py::dtype::of<float>()
                                                                                             : py::dtype::of<double>();
  return py::array(dtype, shape, strides, keep->data, owner);
}

/// A cv::Mat header over a frame array, after checking it: uint8, HxW (grey) or HxWx3 (BGR),
/// C-contiguous, not empty. The header does not own the data.
cv::Mat frame_header(const py::array& a) {
  if (a.dtype().kind() != 'u' || a.itemsize() != 1)
    throw py::type_error("frame must be a uint8 array (HxWx3 BGR or HxW grey), got dtype " +
                         std::string(py::str(a.dtype())));
  const auto nd = a.ndim();
  if (nd != 2 && nd != 3)
    throw py::value_error("frame must be HxW (grey) or HxWx3 (BGR), got " + std::to_string(nd) + " dimensions");
  if (nd == 3 && a.shape(2) != 3)
    throw py::value_error("frame must be HxW (grey) or HxWx3 (BGR), got " + std::to_string(a.shape(2)) +
                          " channels (convert RGBA/BGRA with cv2.cvtColor first)");
  if (a.size() == 0) throw py::value_error("frame is empty (a dimension is 0)");
  if (!(a.flags() & py::array::c_style))
    throw py::value_error("frame must be C-contiguous (a slice or a transpose is not): use numpy.ascontiguousarray");
  if (a.shape(0) > 1 << 15 || a.shape(1) > 1 << 15) throw py::value_error("frame is larger than 32768 pixels a side");
  const int rows = static_cast<int>(a.shape(0)), cols = static_cast<int>(a.shape(1));
  return cv::Mat(rows, cols, nd == 3 ? CV_8UC3 : CV_8UC1, const_cast<void*>(a.data()));
}

py::array_t<double> matx_to_array(const cv::Matx33d& m) {
  py::array_t<double> out({3, 3});
  auto v = out.mutable_unchecked<2>();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v(r, c) = m(r, c);
  return out;
}

py::tuple box_tuple(const cv::Rect2d& b) { return py::make_tuple(b.x, b.y, b.width, b.height); }

// ---------------------------------------------------------------- configuration

std::string fmt_unknown(const std::string& key) { return "unknown configuration key '" + key + "'"; }

/// The configuration as Python sees it: a shared Config, viewed at a section prefix.
struct ConfigView {
  std::shared_ptr<Config> config;
  std::string prefix;  // "" or "filter." etc.
};

const ConfigKey* find_key(std::string_view key) {
  for (const auto& k : config_keys())
    if (k.key == key) return &k;
  return nullptr;
}

bool is_section(std::string_view key) {
  for (const auto& s : config_sections())
    if (!s.key.empty() && s.key == key) return true;
  return false;
}

py::object value_to_python(const ConfigKey& k, const std::string& text) {
  switch (k.kind) {
    case ValueKind::Integer:
    case ValueKind::Unsigned: return py::int_(std::stoll(text));
    case ValueKind::Number: return py::float_(std::stod(text));
    case ValueKind::Boolean: return py::bool_(text == "true");
    case ValueKind::Choice: return py::str(text);
    case ValueKind::IntegerList:
    case ValueKind::Text: return py::module_::import("json").attr("loads")(text);
  }
  return py::str(text);
}

/// A Python value as the YAML text set_config_value reads (JSON is YAML).
std::string python_to_yaml(const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return py::str(v);
  if (py::isinstance<py::float_>(v)) return py::repr(v);
  return py::module_::import("json").attr("dumps")(v).cast<std::string>();
}

/// Sets one key and checks it: a wrong type or an unknown key is ValueError at once, and so is a
/// value out of its bounds. Rules across keys are checked by validate() (and by the Tracker),
/// so keys that depend on each other can be set one after the other.
void set_key(Config& config, const std::string& key, const py::handle& value) {
  Config trial = config;
  set_config_value(trial, key, python_to_yaml(value));
  try {
    validate(trial);
  } catch (const ConfigError& e) {
    Config before = config;
    bool was_valid = true;
    try {
      validate(before);
    } catch (const ConfigError&) {
      was_valid = false;
    }
    if (e.key() == key && was_valid) throw;
  }
  config = trial;
}

void apply_dict(Config& config, const py::dict& d, const std::string& prefix) {
  for (const auto& [k, v] : d) {
    const std::string key = prefix + py::str(k).cast<std::string>();
    if (py::isinstance<py::dict>(v) && is_section(key)) {
      apply_dict(config, v.cast<py::dict>(), key + ".");
    } else {
      set_config_value(config, key, python_to_yaml(v));
    }
  }
}

/// Config from None, a dict, a YAML path, or a Config; validated.
std::shared_ptr<Config> make_config(const py::object& source) {
  auto config = std::make_shared<Config>();
  if (source.is_none()) return config;
  if (py::isinstance<ConfigView>(source)) {
    const auto& view = source.cast<const ConfigView&>();
    *config = *view.config;
  } else if (py::isinstance<py::dict>(source)) {
    apply_dict(*config, source.cast<py::dict>(), "");
  } else if (py::isinstance<py::str>(source) || py::hasattr(source, "__fspath__")) {
    *config = load_config(py::module_::import("os").attr("fspath")(source).cast<std::string>());
  } else {
    throw py::type_error("config must be None, a dict, a YAML file path or an egotrack.Config");
  }
  validate(*config);
  return config;
}

py::object config_get(const ConfigView& v, const std::string& name) {
  const std::string key = v.prefix + name;
  if (is_section(key)) return py::cast(ConfigView{v.config, key + "."});
  if (const ConfigKey* k = find_key(key)) return value_to_python(*k, get_config_value(*v.config, key));
  throw py::attribute_error(fmt_unknown(key));
}

std::vector<std::string> config_children(const ConfigView& v) {
  std::vector<std::string> out;
  auto add = [&](const std::string& key) {
    if (key.rfind(v.prefix, 0) != 0 || key.size() == v.prefix.size()) return;
    const std::string rest = key.substr(v.prefix.size());
    if (rest.find('.') != std::string::npos) return;
    out.push_back(rest);
  };
  for (const auto& s : config_sections()) add(s.key);
  for (const auto& k : config_keys()) add(k.key);
  return out;
}

py::dict config_dict(const ConfigView& v) {
  py::dict d;
  for (const auto& name : config_children(v)) {
    py::object value = config_get(v, name);
    d[py::str(name)] = py::isinstance<ConfigView>(value) ? config_dict(value.cast<const ConfigView&>()) : value;
  }
  return d;
}


// ---------------------------------------------------------------- frames and results

/// A frame as Python holds it (an egotrack::Frame and its buffers).
struct PyFrame {
  std::shared_ptr<Frame> frame;
};

/// What Tracker.process returns: a copy of the TrackerResult's values (particles as an array),
/// plus a view of the evidence that stays valid until the tracker processes the next frame.
struct PyResult {
  int frame = 0;
  bool first = true;
  EgoMotion ego;
  std::vector<Particle> particles;
  std::vector<Cluster> clusters;
  std::vector<Track> tracks;
  std::vector<BoxRecord> backfill;
  StageTimes times;
  // The tracker's evidence of this frame and the tracker's frame count when it was made:
  // render() uses the evidence only while it is still the tracker's newest.
  const MotionEvidence* evidence = nullptr;
  std::shared_ptr<long long> tracker_generation;
  long long generation = 0;
};

py::array_t<float> particles_array(const std::vector<Particle>& ps) {
  py::array_t<float> out({static_cast<py::ssize_t>(ps.size()), py::ssize_t{5}});
  auto v = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const auto n = static_cast<py::ssize_t>(i);
    v(n, 0) = ps[i].x;
    v(n, 1) = ps[i].y;
    v(n, 2) = ps[i].weight;
    v(n, 3) = ps[i].vx;
    v(n, 4) = ps[i].vy;
  }
  return out;
}

/// The Tracker with the state the Python side adds: the frame buffers it converts arrays into.
class PyTracker {
 public:
  explicit PyTracker(const py::object& config)
      : config_(make_config(config)), tracker_(*config_), generation_(std::make_shared<long long>(0)) {}

  PyResult process_frame(const Frame& frame) {
    const TrackerResult* r = nullptr;
    {
      py::gil_scoped_release release;
      r = &tracker_.process(frame);
    }
    next_index_ = frame.index + 1;
    return collect(*r);
  }

  PyResult process_array(const py::array& array, std::optional<int> index) {
    const cv::Mat header = frame_header(array);
    // Two frames in turn: the tracker keeps the previous one (its grey image, shallowly), so
    // the grey image of the new frame goes into the other buffer. Colour stays a view of the
    // caller's array (the pipeline reads only grey); the last two arrays are kept alive.
    Frame& f = frames_[k_];
    k_ ^= 1;
    f.index = index.value_or(next_index_);
    if (f.index < 1) throw py::value_error("index must be >= 1 (frames count from 1)");
    f.timestamp = f.index / 30.0;
    f.source = "<array>";
    {
      py::gil_scoped_release release;
      if (header.channels() == 3) {
        f.color = header;
        cv::cvtColor(header, f.gray, cv::COLOR_BGR2GRAY);
      } else {
        f.color = cv::Mat();
        header.copyTo(f.gray);  // a copy: the caller may overwrite its array before the next frame
      }
    }
    arrays_[k_] = array;
    return process_frame(f);
  }

  [[nodiscard]] const Config& config() const { return *config_; }
  void reset() {
    tracker_.reset();
    next_index_ = 1;
  }
  [[nodiscard]] std::string estimator() const { return std::string(tracker_.estimator_name()); }

 private:
  PyResult collect(const TrackerResult& r) {
    PyResult out;
    out.frame = r.frame;
    out.first = r.first;
    out.ego = r.ego;
    out.particles = r.particles;
    out.clusters = r.clusters;
    out.tracks = r.tracks;
    out.backfill = r.backfill;
    out.times = r.times;
    out.evidence = r.evidence;
    out.tracker_generation = generation_;
    out.generation = ++*generation_;
    return out;
  }

  std::shared_ptr<Config> config_;
  Tracker tracker_;
  std::shared_ptr<long long> generation_;
  Frame frames_[2];
  py::object arrays_[2];
  int k_ = 0;
  int next_index_ = 1;
};

// ---------------------------------------------------------------- scoring

/// Boxes from a MOTChallenge path, or rows (frame, id, left, top, width, height[, conf[, class]]).
std::vector<BoxRecord> to_boxes(const py::object& source, bool ground_truth) {
  if (py::isinstance<py::str>(source) || py::hasattr(source, "__fspath__")) {
    const fs::path path = py::module_::import("os").attr("fspath")(source).cast<std::string>();
    if (ground_truth && fs::is_directory(path)) {
      const DatasetInput input = resolve_dataset(path);
      if (input.root) throw InputError(path.string() + ": a dataset root; give one sequence (or its gt file)");
      return read_sequence_ground_truth(input.sequences.front());
    }
    return read_mot(path);
  }
  std::vector<BoxRecord> out;
  for (const auto& row_handle : source) {
    const auto row = py::reinterpret_borrow<py::sequence>(row_handle);
    if (row.size() < 6) throw py::value_error("a box row needs at least 6 values: frame, id, left, top, width, height");
    BoxRecord r;
    r.frame = py::cast<int>(py::int_(row[0]));
    r.id = py::cast<int>(py::int_(row[1]));
    r.box = {row[2].cast<double>(), row[3].cast<double>(), row[4].cast<double>(), row[5].cast<double>()};
    r.confidence = row.size() > 6 ? row[6].cast<double>() : 1.0;
    r.object_class = row.size() > 7 ? py::cast<int>(py::int_(row[7])) : (ground_truth ? 1 : -1);
    if (!ground_truth && row.size() <= 7) r.object_class = -1;
    out.push_back(r);
  }
  return out;
}

py::object json_to_python(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

}  // namespace

PYBIND11_MODULE(egotrack, m) {
  m.doc() =
      "egotrack: detect and track objects that move on their own in video from a moving camera.\n\n"
      "    import egotrack\n"
      "    tracker = egotrack.Tracker({'filter': {'n_max': 3000}})\n"
      "    for frame in egotrack.FrameSequence('data/sample'):\n"
      "        result = tracker.process(frame)      # or a HxWx3 uint8 BGR / HxW grey array\n"
      "        for t in result.confirmed():\n"
      "            print(frame.index, t.id, t.box)   # (left, top, width, height), pixels\n\n"
      "See docs/python.md.";
  m.attr("__version__") = "0.1.0";

  static py::exception<InputError> input_error(m, "InputError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ConfigError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const InputError& e) {
      input_error(e.what());
    }
  });

  py::class_<ConfigView>(m, "Config",
                         "The configuration: every key of every stage as attributes (config.filter.n_max), from\n"
                         "egotrack's own key list, so it always matches `egotrack config --dump`.\n\n"
                         "Config(source=None): defaults, a dict ({'filter': {'n_max': 8000}} or\n"
                         "{'filter.n_max': 8000}), a YAML file path, or another Config (copied).\n"
                         "Setting a key checks its type and bounds at once (ValueError naming the key); rules across\n"
                         "keys are checked by validate() and by Tracker().")
      .def(py::init([](const py::object& source) { return ConfigView{make_config(source), ""}; }),
           py::arg("source") = py::none())
      .def("__getattr__", &config_get, py::arg("name"))
      .def("__setattr__",
           [](ConfigView& v, const std::string& name, const py::object& value) {
             const std::string key = v.prefix + name;
             if (is_section(key)) throw py::attribute_error(key + " is a section; set its keys");
             if (find_key(key) == nullptr) throw py::attribute_error(fmt_unknown(key));
             set_key(*v.config, key, value);
           })
      .def(
          "__getitem__",
          [](const ConfigView& v, const std::string& key) {
            if (find_key(v.prefix + key) == nullptr && !is_section(v.prefix + key)) throw py::key_error(fmt_unknown(key));
            return config_get(ConfigView{v.config, ""}, v.prefix + key);
          },
          "config['filter.n_max']: a key by its dotted name.")
      .def(
          "__setitem__",
          [](ConfigView& v, const std::string& key, const py::object& value) {
            if (find_key(v.prefix + key) == nullptr) throw py::key_error(fmt_unknown(v.prefix + key));
            set_key(*v.config, v.prefix + key, value);
          },
          "config['filter.n_max'] = 8000")
      .def("__dir__", &config_children)
      .def("keys", &config_children, "The names of the keys and sections at this level.")
      .def("to_dict", &config_dict, "The keys at this level and below as nested dicts.")
      .def(
          "to_yaml", [](const ConfigView& v) { return dump_config_yaml(*v.config); },
          "The whole configuration as commented YAML (what `egotrack config --dump` prints).")
      .def(
          "validate", [](const ConfigView& v) { validate(*v.config); },
          "Checks every key and every rule across keys; ValueError naming the first bad key.")
      .def(
          "update",
          [](ConfigView& v, const py::dict& d) {
            Config trial = *v.config;
            apply_dict(trial, d, v.prefix);
            validate(trial);
            *v.config = trial;
          },
          py::arg("values"), "Sets several keys from a (nested or dotted) dict, then validates them together.")
      .def(
          "copy", [](const ConfigView& v) { return ConfigView{std::make_shared<Config>(*v.config), v.prefix}; },
          "An independent copy.")
      .def("__repr__",
           [](const ConfigView& v) {
             return "egotrack.Config(" + (v.prefix.empty() ? std::string() : "'" + v.prefix.substr(0, v.prefix.size() - 1) + "': ") +
                    py::repr(config_dict(v)).cast<std::string>() + ")";
           })
      .def_static(
          "describe",
          [](const std::string& key) {
            const ConfigKey* k = find_key(key);
            if (k == nullptr) throw py::key_error(fmt_unknown(key));
            py::dict d;
            d["key"] = k->key;
            d["doc"] = k->doc;
            d["choices"] = k->choices;
            d["bounds"] = k->bounds;
            return d;
          },
          py::arg("key"), "The doc, choices and bounds of one dotted key ('filter.n_max').")
      .def_static(
          "all_keys",
          [] {
            std::vector<std::string> out;
            for (const auto& k : config_keys()) out.push_back(k.key);
            return out;
          },
          "Every dotted key, in dump order.");

  py::class_<PyFrame>(m, "Frame", "One frame: index (1-based position in the input), timestamp, color (HxWx3 BGR\n"
                                  "uint8), gray (HxW uint8) and source (the file). The arrays share the frame's memory.")
      .def_property_readonly("index", [](const PyFrame& f) { return f.frame->index; })
      .def_property_readonly("timestamp", [](const PyFrame& f) { return f.frame->timestamp; })
      .def_property_readonly("source", [](const PyFrame& f) { return f.frame->source; })
      .def_property_readonly("color", [](const PyFrame& f) { return to_array(f.frame->color); })
      .def_property_readonly("gray", [](const PyFrame& f) { return to_array(f.frame->gray); })
      .def_property_readonly("shape", [](const PyFrame& f) { return py::make_tuple(f.frame->gray.rows, f.frame->gray.cols); })
      .def("__repr__", [](const PyFrame& f) {
        return "<egotrack.Frame " + std::to_string(f.frame->index) + " " + std::to_string(f.frame->gray.cols) + "x" +
               std::to_string(f.frame->gray.rows) + " " + f.frame->source + ">";
      });

  py::class_<FrameSequence>(m, "FrameSequence",
                            "FrameSequence(path, stride=1, first=1, last=0, resize=None, strict=False, max_width=640)\n\n"
                            "The frames of a folder of images (natural order of names), an image or a video file, as\n"
                            "the command line reads them: iterate it for egotrack.Frame objects. first/last are\n"
                            "1-based positions in the input (last 0 = to the end); resize is (width, height);\n"
                            "without it, wider input is scaled down to max_width (the working size, as the command\n"
                            "line's working_width; 0 = the input's size). to_input_scale carries boxes back.")
      .def(py::init([](const py::object& path, int stride, int first, int last, std::optional<std::pair<int, int>> resize,
                       bool strict, int max_width) {
             FrameSequenceOptions o;
             o.stride = stride;
             o.first = first;
             o.last = last;
             if (resize) o.resize = {resize->first, resize->second};
             o.strict = strict;
             o.max_width = max_width;
             const std::string p = py::module_::import("os").attr("fspath")(path).cast<std::string>();
             return std::make_unique<FrameSequence>(p, o);
           }),
           py::arg("path"), py::arg("stride") = 1, py::arg("first") = 1, py::arg("last") = 0,
           py::arg("resize") = py::none(), py::arg("strict") = false,
           py::arg("max_width") = TrackerConfig{}.working_width)
      .def("__iter__", [](FrameSequence& s) -> FrameSequence& { return s; }, py::return_value_policy::reference_internal)
      .def("__next__",
           [](FrameSequence& s) {
             auto f = std::make_shared<Frame>();
             bool ok = false;
             {
               py::gil_scoped_release release;
               ok = s.next(*f);
             }
             if (!ok) throw py::stop_iteration();
             return PyFrame{f};
           })
      .def("__len__", &FrameSequence::size, "Frames it will yield (0 for a video that does not say).")
      .def_property_readonly("fps", &FrameSequence::fps, "Frames per second (30 when the input does not say).")
      .def_property_readonly("path", [](const FrameSequence& s) { return s.path().string(); })
      .def_property_readonly("to_input_scale",
                             [](const FrameSequence& s) {
                               const auto p = s.to_input_scale();
                               return py::make_tuple(p.x, p.y);
                             },
                             "(sx, sy) that carry resized pixels back to the input's.");

  py::class_<EgoMotion>(m, "EgoMotion", "The camera's motion from the previous processed frame to this one.")
      .def_readonly("ok", &EgoMotion::ok, "Whether the estimate is trustworthy (else the warp is the identity).")
      .def_property_readonly("H_cur_prev", [](const EgoMotion& e) { return matx_to_array(e.warp.H_cur_prev); },
                             "3x3 array mapping a pixel of the previous frame to the current one.")
      .def_property_readonly("model", [](const EgoMotion& e) { return std::string(to_string(e.warp.model)); })
      .def_property_readonly("params", [](const EgoMotion& e) { return e.warp.params; })
      .def_readonly("features", &EgoMotion::features)
      .def_readonly("matches", &EgoMotion::matches)
      .def_readonly("inliers", &EgoMotion::inliers)
      .def_readonly("rms", &EgoMotion::rms, "Residual RMS over the inliers, pixels.")
      .def_readonly("confidence", &EgoMotion::confidence)
      .def_readonly("estimator", &EgoMotion::estimator)
      .def_readonly("message", &EgoMotion::message, "Why it is not ok, or empty.");

  py::class_<Track>(m, "Track", "A tracked object: box is (left, top, width, height) in the frame's pixels.")
      .def_readonly("id", &Track::id)
      .def_property_readonly("state",
                             [](const Track& t) {
                               return t.state == TrackState::Confirmed ? "confirmed"
                                      : t.state == TrackState::Ended   ? "ended"
                                                                       : "tentative";
                             })
      .def_property_readonly("box", [](const Track& t) { return box_tuple(t.box); })
      .def_property_readonly("centre", [](const Track& t) { return py::make_tuple(t.centre.x, t.centre.y); })
      .def_property_readonly("velocity", [](const Track& t) { return py::make_tuple(t.velocity.x, t.velocity.y); },
                             "Pixels per frame.")
      .def_readonly("confidence", &Track::confidence)
      .def_readonly("age", &Track::age)
      .def_readonly("hits", &Track::hits)
      .def_readonly("misses", &Track::misses)
      .def("__repr__", [](const Track& t) {
        std::ostringstream s;
        s << "<egotrack.Track " << t.id << " box=(" << t.box.x << ", " << t.box.y << ", " << t.box.width << ", "
          << t.box.height << ") confidence=" << t.confidence << ">";
        return s.str();
      });

  py::class_<Cluster>(m, "Cluster", "A group of particles on one thing, with amcl-style statistics.")
      .def_readonly("num_particles", &Cluster::num_particles)
      .def_readonly("mass", &Cluster::mass, "Sum of the particles' weights.")
      .def_property_readonly("mean", [](const Cluster& c) { return py::make_tuple(c.mean.x, c.mean.y); })
      .def_property_readonly("covariance",
                             [](const Cluster& c) {
                               py::array_t<double> a({2, 2});
                               auto v = a.mutable_unchecked<2>();
                               for (int r = 0; r < 2; ++r)
                                 for (int k = 0; k < 2; ++k) v(r, k) = c.covariance(r, k);
                               return a;
                             })
      .def_property_readonly("velocity", [](const Cluster& c) { return py::make_tuple(c.velocity.x, c.velocity.y); })
      .def_property_readonly("box", [](const Cluster& c) { return box_tuple(c.box); })
      .def_readonly("evidence", &Cluster::evidence, "Mean difference inside the box.");

  py::class_<PyResult>(m, "Result", "What Tracker.process returns for one frame.")
      .def_readonly("frame", &PyResult::frame, "The frame's index.")
      .def_readonly("first", &PyResult::first, "The first frame: no ego-motion or evidence yet.")
      .def_readonly("ego", &PyResult::ego)
      .def_readonly("clusters", &PyResult::clusters)
      .def_readonly("tracks", &PyResult::tracks, "Live tracks (tentative and confirmed) and those ended now.")
      .def_property_readonly(
          "backfill",
          [](const PyResult& r) {
            py::list out;
            for (const BoxRecord& b : r.backfill) out.append(py::make_tuple(b.frame, b.id, box_tuple(b.box), b.confidence));
            return out;
          },
          "With tracks.backfill > 0: (frame, id, (left, top, width, height), confidence) of the earlier\n"
          "frames of the tracks confirmed at this frame, while they were tentative (as tracks.txt has them).")
      .def_property_readonly("particles", [](const PyResult& r) { return particles_array(r.particles); },
                             "Nx5 float32 array: x, y, weight, vx, vy (own velocity, pixels per frame).")
      .def_property_readonly("times",
                             [](const PyResult& r) {
                               py::dict d;
                               d["ego"] = r.times.ego;
                               d["compensation"] = r.times.compensation;
                               d["filter"] = r.times.filter;
                               d["clusters"] = r.times.clusters;
                               d["tracks"] = r.times.tracks;
                               return d;
                             },
                             "Milliseconds per stage.")
      .def(
          "confirmed",
          [](const PyResult& r) {
            std::vector<Track> out;
            for (const auto& t : r.tracks)
              if (t.state == TrackState::Confirmed) out.push_back(t);
            return out;
          },
          "The confirmed tracks of this frame.");

  py::class_<PyTracker>(m, "Tracker",
                        "Tracker(config=None)\n\n"
                        "The pipeline: ego-motion, compensated difference, adaptive particle filter, clusters,\n"
                        "tracks. config: None (defaults), a dict, a YAML path or an egotrack.Config; a bad value\n"
                        "raises ValueError naming the key. Frames must come in order and keep one size.")
      .def(py::init<const py::object&>(), py::arg("config") = py::none())
      .def(
          "process", [](PyTracker& t, const PyFrame& f) { return t.process_frame(*f.frame); }, py::arg("frame"),
           "process(frame) -> Result, for an egotrack.Frame (from FrameSequence).")
      .def("process", &PyTracker::process_array, py::arg("frame"), py::arg("index") = py::none(),
           "process(array, index=None) -> Result, for an HxWx3 uint8 BGR (OpenCV's order) or HxW grey\n"
           "array, C-contiguous. index: the frame's number (default: one more than the last). TypeError\n"
           "for another dtype, ValueError for another shape, 4 channels, a non-contiguous or empty array.")
      .def("reset", &PyTracker::reset, "Forgets all state; the next frame is the first.")
      .def_property_readonly("config", [](const PyTracker& t) { return ConfigView{std::make_shared<Config>(t.config()), ""}; },
                             "A copy of the configuration in use.")
      .def_property_readonly("estimator", &PyTracker::estimator, "The ego-motion estimator's name.");

  m.def(
      "evaluate",
      [](const py::object& gt, const py::object& tracks, std::optional<double> iou, std::optional<std::vector<int>> classes,
         bool per_frame) {
        EvaluationOptions o;
        if (iou) o.iou = *iou;
        if (classes) o.classes = *classes;
        validate(static_cast<const EvaluationConfig&>(o));
        const auto g = to_boxes(gt, true);
        const auto r = to_boxes(tracks, false);
        EvaluationReport report;
        {
          py::gil_scoped_release release;
          report = evaluate(g, r, o);
        }
        return json_to_python(evaluation_json(report, o, per_frame, false));
      },
      py::arg("gt"), py::arg("tracks"), py::arg("iou") = py::none(), py::arg("classes") = py::none(),
      py::arg("per_frame") = false,
      "evaluate(gt, tracks, iou=0.5, classes=[1], per_frame=False) -> dict\n\n"
      "Scores tracks against ground truth, the same numbers as `egotrack eval --json`. gt: a\n"
      "MOTChallenge file, a sequence folder whose layout has ground truth (MOT gt/gt.txt, KITTI\n"
      "label_02, DAVIS masks) or rows (frame, id, left, top, width, height[, conf[, class]]); tracks: a\n"
      "file or rows (frame, id, left, top, width, height[, conf]).");

  m.def(
      "render",
      [](const PyFrame& frame, const PyResult& r, bool panels, const py::object& config) {
        RenderConfig rc = make_config(config)->render;
        rc.panels = rc.panels || panels;
        const bool fresh = r.tracker_generation && *r.tracker_generation == r.generation;
        if (rc.panels && !r.first && !fresh)
          throw py::value_error("render(panels=True) needs the evidence of the tracker's newest frame: render before "
                                "processing the next one");
        Renderer renderer(rc);
        RenderInput in{*frame.frame};
        in.evidence = fresh ? r.evidence : nullptr;
        in.particles = r.particles;
        in.clusters = r.clusters;
        in.tracks = r.tracks;
        in.ego = r.first ? nullptr : &r.ego;
        return to_array(renderer.render(in).clone());
      },
      py::arg("frame"), py::arg("result"), py::arg("panels") = false, py::arg("config") = py::none(),
      "render(frame, result, panels=False, config=None) -> HxWx3 uint8 BGR array\n\n"
      "The particle overlay of one frame (particles by weight, cluster ellipses, tracks), as the\n"
      "command line's video draws it; panels=True adds the uncompensated and compensated difference\n"
      "(render before processing the next frame). config: render.* keys (a dict, path or Config).");

  m.def(
      "read_mot", [](const py::object& path) {
        py::list rows;
        for (const auto& r : to_boxes(path, false))
          rows.append(py::make_tuple(r.frame, r.id, r.box.x, r.box.y, r.box.width, r.box.height, r.confidence));
        return rows;
      },
      py::arg("path"), "Rows (frame, id, left, top, width, height, conf) of a MOTChallenge file.");
}
