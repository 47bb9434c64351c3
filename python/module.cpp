// The Python module diffeocert._diffeocert (pybind11): the same library the
// CLI uses, on numpy arrays. The public API is re-exported (and documented)
// by python/diffeocert/__init__.py. Long calls release the GIL.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <tbb/global_control.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>

#include <diffeocert/api/certify_job.h>
#include <diffeocert/api/plan_job.h>
#include <diffeocert/api/property_file.h>
#include <diffeocert/api/train_job.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/reports/html_report.h>
#include <diffeocert/reports/junit_report.h>
#include <diffeocert/reports/markdown_report.h>
#include <diffeocert/reports/write_reports.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>
#include <diffeocert/train/trainer.h>
#include <diffeocert/version.h>

namespace py = pybind11;
using namespace diffeocert;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// nlohmann::json <-> Python objects through the json module (exact for doubles:
// both sides use shortest round-trip text).
py::object ToPython(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}
nlohmann::json FromPython(const py::handle& o) {
  const std::string text = py::module_::import("json").attr("dumps")(o).cast<std::string>();
  return nlohmann::json::parse(text);
}

struct Model {
  std::string path;
  std::string sha256;
  std::shared_ptr<const DiffeoMap> map;
};

Model LoadModel(const std::string& path) {
  Model m;
  m.path = path;
  {
    py::gil_scoped_release release;
    m.map = std::shared_ptr<const DiffeoMap>(LoadMap(path).release());
    m.sha256 = path == "shear" ? "" : Sha256Hex(ReadFileToString(path));
  }
  return m;
}

// (N, dim) or (dim,) -> dim x N; throws ValueError on shape or non-finite values.
PointBatch ToBatch(const Array& a, int dim, const char* what) {
  if (a.ndim() == 1 && a.shape(0) == dim) {
    PointBatch x(dim, 1);
    for (int r = 0; r < dim; ++r) x(r, 0) = a.data()[r];
    if (!x.allFinite()) throw py::value_error(std::string(what) + ": values must be finite");
    return x;
  }
  if (a.ndim() != 2 || a.shape(1) != dim)
    throw py::value_error(std::string(what) + ": expected an array of shape (N, " + std::to_string(dim) + ")");
  // C-order (N, dim) is column-major (dim, N): one copy, no transpose.
  const PointBatch x = Eigen::Map<const Eigen::MatrixXd>(a.data(), dim, a.shape(0));
  if (!x.allFinite()) throw py::value_error(std::string(what) + ": values must be finite");
  return x;
}

Array FromBatch(const PointBatch& x) {
  Array out({static_cast<py::ssize_t>(x.cols()), static_cast<py::ssize_t>(x.rows())});
  Eigen::Map<Eigen::MatrixXd>(out.mutable_data(), x.rows(), x.cols()) = x;
  return out;
}

py::tuple Eval(const Model& m, const Array& points, bool jacobian) {
  const int n = m.map->dim();
  const PointBatch x = ToBatch(points, n, "points");
  PointBatch y;
  Eigen::MatrixXd J;
  {
    py::gil_scoped_release release;
    if (jacobian)
      m.map->EvaluateWithJacobian(x, &y, &J);
    else
      m.map->Evaluate(x, &y);
  }
  if (!jacobian) return py::make_tuple(FromBatch(y), py::none());
  // J column i holds G(x_i) column-major; numpy wants [i][r][c] = d g_r / d x_c.
  Array jac({static_cast<py::ssize_t>(x.cols()), static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(n)});
  double* out = jac.mutable_data();
  for (Eigen::Index i = 0; i < x.cols(); ++i)
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c) out[(i * n + r) * n + c] = J(r + n * c, i);
  return py::make_tuple(FromBatch(y), jac);
}

py::object Inverse(const Model& m, const Array& z, bool return_stats) {
  const PointBatch zb = ToBatch(z, m.map->dim(), "z");
  PointBatch x;
  InverseStats stats;
  {
    py::gil_scoped_release release;
    x = m.map->Inverse(zb, {}, &stats);
  }
  if (!return_stats) return FromBatch(x);
  py::dict s;
  s["points"] = stats.points;
  s["unconverged"] = stats.unconverged;
  s["max_relative_residual"] = stats.max_relative_residual;
  s["mean_newton_iterations"] = stats.mean_newton_iterations;
  s["seconds"] = stats.seconds;
  return py::make_tuple(FromBatch(x), s);
}

std::optional<std::vector<double>> NumbersOf(const py::object& o, const char* what) {
  if (o.is_none()) return std::nullopt;
  if (py::isinstance<py::float_>(o) || py::isinstance<py::int_>(o)) return std::vector<double>{o.cast<double>()};
  try {
    return o.cast<std::vector<double>>();
  } catch (const py::cast_error&) {
    throw py::type_error(std::string(what) + ": expected a number or a sequence of numbers");
  }
}

std::optional<Eigen::Vector2d> PointArg(const py::object& o, const char* what) {
  const auto v = NumbersOf(o, what);
  if (!v) return std::nullopt;
  if (v->size() != 2) throw py::value_error(std::string(what) + ": expected a point (x, y)");
  return Eigen::Vector2d((*v)[0], (*v)[1]);
}

py::object Certify(const py::object& model, const std::optional<std::string>& property, const py::object& safe_set,
                   const py::object& center_point, const py::object& center, const py::object& radius,
                   const py::object& input_scale, const py::object& input_offset, std::optional<double> lambda,
                   std::optional<std::string> method, std::optional<double> tolerance, std::optional<std::string> data,
                   const py::object& goals, std::optional<std::string> units, std::optional<double> min_coverage,
                   std::optional<double> max_velocity, std::optional<double> max_kappa, std::optional<double> min_sigma,
                   int threads, bool search, bool coverage, bool local_bounds, std::optional<bool> figures,
                   const std::string& json, const std::string& html, const std::string& junit,
                   const std::string& markdown, const std::string& figures_dir,
                   const std::function<void(py::dict)>& progress) {
  Model m = py::isinstance<Model>(model) ? model.cast<Model>() : LoadModel(model.cast<std::string>());
  api::CertifyJob job;
  job.model = m.path;
  api::PropertySpec file_spec;
  if (property) {
    const api::PropertyFile pf = api::ReadPropertyFile(*property);
    file_spec = pf.spec;
    job.property_path = pf.path;
    job.property_sha256 = pf.sha256;
  }
  api::PropertySpec o;
  if (!safe_set.is_none()) {
    if (py::isinstance<py::dict>(safe_set)) {  // a GeoJSON object
      o.safe_set = api::SafeSetSource{api::SafeSetSource::Kind::kGeoJson, FromPython(safe_set).dump()};
    } else {
      std::string text = py::str(safe_set).cast<std::string>();  // str or os.PathLike
      if (py::hasattr(safe_set, "__fspath__")) text = safe_set.attr("__fspath__")().cast<std::string>();
      o.safe_set = api::SafeSetSource::Guess(text);
    }
  }
  o.center_point = PointArg(center_point, "center_point");
  o.center = PointArg(center, "center");
  if (o.center && o.center_point) throw py::value_error("give center_point or center, not both");
  if (o.center)
    job.center_given_by = "center argument";
  else if (o.center_point)
    job.center_given_by = "center_point argument";
  else if (file_spec.center || file_spec.center_point)
    job.center_given_by = "property file " + job.property_path + (file_spec.center ? " (center)" : " (center_point)");
  if (!radius.is_none()) {
    if (py::isinstance<py::str>(radius)) {
      if (radius.cast<std::string>() != "max") throw py::value_error("radius: expected a number >= 0 or 'max'");
      o.radius_max = true;
    } else {
      const double r = radius.cast<double>();
      if (!(r >= 0)) throw py::value_error("radius: expected a number >= 0 or 'max'");
      o.radius = r;
    }
  }
  o.input_scale = NumbersOf(input_scale, "input_scale");
  o.input_offset = NumbersOf(input_offset, "input_offset");
  o.lambda = lambda;
  o.method = method;
  o.tolerance = tolerance;
  o.data = data;
  o.world_unit = units;
  if (!goals.is_none())
    for (const auto& g : goals) o.goals.push_back(*PointArg(py::reinterpret_borrow<py::object>(g), "goals"));
  o.gates.min_coverage = min_coverage;
  o.gates.max_velocity = max_velocity;
  o.gates.max_kappa = max_kappa;
  o.gates.min_sigma = min_sigma;
  job.property = file_spec.MergedWith(o);
  job.threads = threads;
  job.run_search = search;
  job.measure_coverage = coverage;
  job.measure_local_bounds = local_bounds;
  // As the CLI: the figures' data only for an output that draws it, unless asked.
  job.figures = figures.value_or(!html.empty() || !figures_dir.empty());
  const reports::ReportPaths paths{json, html, junit, markdown, figures_dir};
  // The engines' progress (verify/progress.h) as a dict per update. The
  // engines call it serialised but from worker threads, and it must not
  // throw: the first exception the callback raises is kept and raised once
  // the job is done (its result is then dropped, nothing is written).
  std::optional<py::error_already_set> raised;
  if (progress) {
    job.progress = [&progress, &raised](const verify::ProgressUpdate& u) {
      py::gil_scoped_acquire acquire;
      if (raised) return;
      try {
        py::dict d;
        d["stage"] = u.stage;
        d["done"] = u.done;
        d["total"] = u.total;
        if (std::isfinite(u.lower_bound)) d["lower_bound"] = u.lower_bound;
        if (std::isfinite(u.upper_bound)) d["upper_bound"] = u.upper_bound;
        d["bound_name"] = u.bound_name;
        if (u.count >= 0) d[py::str(u.count_name[0] ? u.count_name : "count")] = u.count;
        progress(d);
      } catch (py::error_already_set& e) {
        raised.emplace(std::move(e));
      }
    };
  }
  api::CertifyOutcome out;
  {
    py::gil_scoped_release release;
    reports::CheckReportPaths(paths);
    out = api::RunCertify(job, *m.map, m.sha256);
    if (!raised) reports::WriteReports(out.certificate, paths);
  }
  if (raised) throw std::move(*raised);
  return ToPython(out.certificate);
}

// A point as the job's text "x,y" (shortest round-trip digits: the same
// double back), or "" for None.
std::string PointText(const py::object& o, const char* what) {
  const auto p = PointArg(o, what);
  if (!p) return "";
  std::string out;
  for (int i = 0; i < 2; ++i) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof(buf), (*p)(i));
    if (i) out += ',';
    out.append(buf, r.ptr);
  }
  return out;
}
std::string PathText(const py::object& o) {
  if (o.is_none()) return "";
  if (py::hasattr(o, "__fspath__")) return o.attr("__fspath__")().cast<std::string>();
  return py::str(o).cast<std::string>();
}
std::string NumbersText(const py::object& o, const char* what) {
  const auto v = NumbersOf(o, what);
  if (!v) return "";
  std::string out;
  for (size_t i = 0; i < v->size(); ++i) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof(buf), (*v)[i]);
    if (i) out += ',';
    out.append(buf, r.ptr);
  }
  return out;
}

// `plan` as the CLI runs it (api/plan_job.h), keyword arguments for flags.
py::object Plan(const py::object& certificate, const py::object& model, const py::object& scenario,
                const py::object& safe_set, const py::object& start, const py::object& goal, const py::object& starts,
                const py::object& goals, const py::object& goal_path, const py::object& center,
                std::optional<double> radius, const std::string& flow, std::optional<double> lambda,
                std::optional<double> t_final, std::optional<int> samples, std::optional<double> arrival_tolerance,
                double goal_speed_bound, bool closed_loop, bool skip_outside, bool compare_gradient_flow,
                bool cold_inverse, const py::object& input_scale, const py::object& input_offset, bool reproducible,
                int threads, const std::string& json, const std::string& csv, const std::string& svg,
                std::optional<double> speed_limit, const std::function<void(std::string)>& on_note) {
  api::PlanJob job;
  job.certificate = PathText(certificate);
  job.model = py::isinstance<Model>(model) ? model.cast<Model>().path : PathText(model);
  job.scenario = PathText(scenario);
  job.safe_set = PathText(safe_set);
  job.start = PointText(start, "start");
  job.goal = PointText(goal, "goal");
  job.starts = PathText(starts);
  job.goals = PathText(goals);
  job.goal_path = PathText(goal_path);
  job.center = PointText(center, "center");
  if (radius) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof(buf), *radius);
    job.radius.assign(buf, r.ptr);
  }
  job.flow = flow;
  if (flow != "natural-gradient" && flow != "finite-time")
    throw py::value_error("flow: expected 'natural-gradient' or 'finite-time'");
  if (lambda) job.options.lambda = *lambda;
  if (t_final) job.options.t_final = *t_final;
  if (samples) job.options.samples = *samples;
  if (arrival_tolerance) job.options.arrival_tolerance = *arrival_tolerance;
  job.goal_speed_bound = goal_speed_bound;
  job.closed_loop = closed_loop;
  job.skip_outside = skip_outside;
  job.compare_gradient_flow = compare_gradient_flow;
  job.cold_inverse = cold_inverse;
  job.input_scale = NumbersText(input_scale, "input_scale");
  job.input_offset = NumbersText(input_offset, "input_offset");
  job.reproducible = reproducible;
  if (speed_limit) {
    if (!(*speed_limit > 0 && std::isfinite(*speed_limit)))
      throw py::value_error("speed_limit: must be a finite number > 0 (world units per second)");
    job.speed_limit = *speed_limit;
  }
  if (on_note)
    job.on_note = [&](const std::string& line) {
      py::gil_scoped_acquire acquire;
      on_note(line);
    };
  api::PlanOutcome out;
  {
    py::gil_scoped_release release;
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    api::ApplyPlanDefaults(&job, lambda.has_value(), t_final.has_value());
    out = api::RunPlanJob(job, {!csv.empty(), !svg.empty()});
    if (!csv.empty()) WriteFileAtomically(csv, out.csv);
    if (!svg.empty()) WriteFileAtomically(svg, out.svg);
    if (!json.empty()) WriteFileAtomically(json, out.plan.dump(1) + "\n");
  }
  return ToPython(out.plan);
}

// `diffeocert train` as one call: the same job (api/train_job.h), so the same
// arguments give the same model as the CLI (with safe_set and no config: the
// own-map recipe, the map's own coordinates, goal required).
std::string Train(const py::object& config, const std::string& out, const std::optional<std::string>& safe_set,
                  const std::optional<std::string>& goal, const std::optional<double>& robot_radius, bool sphere_world,
                  const std::optional<std::string>& data, std::optional<int> epochs, std::optional<int64_t> seed,
                  std::optional<int> threads, const std::optional<std::string>& log,
                  const std::optional<std::string>& report, const std::function<void(py::dict)>& progress) {
  api::TrainJob job;
  if (py::isinstance<py::dict>(config)) {
    job.config_value = train::TrainConfigFromJson(FromPython(config).dump(), "config");
    job.config_name = "the config dict";
  } else if (!config.is_none()) {
    job.config = py::str(config).cast<std::string>();
  }
  job.out = out;
  job.safe_set = safe_set.value_or("");
  job.goal = goal.value_or("");
  job.robot_radius = robot_radius;
  job.sphere_world = sphere_world;
  job.data = data.value_or("");
  job.epochs = epochs;
  job.seed = seed;
  job.threads = threads.value_or(0);
  job.log = log.value_or("");
  job.no_report = !report.has_value();
  job.report = report.value_or("");
  if (progress) {
    job.on_log = [&progress](const train::EpochLog& e) {
      py::gil_scoped_acquire acquire;
      py::dict entry;
      entry["epoch"] = e.epoch;
      entry["loss"] = e.loss;
      entry["loss_safe"] = e.loss_safe;
      entry["loss_unsafe"] = e.loss_unsafe;
      entry["learning_rate"] = e.learning_rate;
      entry["seconds"] = e.seconds;
      entry["mu"] = e.mu;
      entry["nu"] = e.nu;
      if (std::isfinite(e.coverage)) entry["coverage"] = e.coverage;
      progress(entry);
    };
  }
  {
    py::gil_scoped_release release;
    api::RunTrainJob(job);
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(_diffeocert, m) {
  m.doc() = "diffeocert: certify learned BiLipNet motion planners (C++ core)";
  m.attr("__version__") = DIFFEOCERT_VERSION;

  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  // Invalid options (diffeocert::InvalidOptions): a ValueError that is also a
  // diffeocert.Error with exit_code 64, as the CLI's usage error.
  static PyObject* invalid_options = [] {
    PyObject* bases = PyTuple_Pack(2, error.ptr(), PyExc_ValueError);
    PyObject* type = PyErr_NewException("diffeocert.InvalidOptions", bases, nullptr);
    Py_DECREF(bases);
    return type;
  }();
  m.attr("InvalidOptions") = py::reinterpret_borrow<py::object>(invalid_options);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InvalidOptions& e) {
      py::object instance = py::reinterpret_borrow<py::object>(invalid_options)(e.what());
      instance.attr("exit_code") = static_cast<int>(e.code());
      PyErr_SetObject(invalid_options, instance.ptr());
    } catch (const Error& e) {
      py::object instance = py::reinterpret_borrow<py::object>(error.ptr())(e.what());
      instance.attr("exit_code") = static_cast<int>(e.code());
      PyErr_SetObject(error.ptr(), instance.ptr());
    }
  });

  py::class_<Model>(m, "Model", "A map g loaded from a .safetensors file (or the built-in 'shear').")
      .def_readonly("path", &Model::path)
      .def_readonly("sha256", &Model::sha256)
      .def_property_readonly("dim", [](const Model& x) { return x.map->dim(); })
      .def_property_readonly("kind", [](const Model& x) { return x.map->kind(); })
      .def_property_readonly("architecture", [](const Model& x) { return ToPython(api::ArchitectureJson(*x.map)); })
      .def_property_readonly("metadata",
                             [](const Model& x) {
                               py::dict d;
                               if (const auto* metadata = x.map->metadata())
                                 for (const auto& [k, v] : *metadata) d[py::str(k)] = v;
                               return d;
                             })
      .def("eval", &Eval, py::arg("points"), py::arg("jacobian") = true,
           "g(x) and the Jacobian at model points: points (N, 2) -> (g (N, 2), J (N, 2, 2)), "
           "J[i, r, c] = d g_r / d x_c (None with jacobian=False).")
      .def("inverse", &Inverse, py::arg("z"), py::arg("return_stats") = false,
           "x = g^{-1}(z) for z (N, 2), model coordinates; with return_stats=True also a dict of residuals.")
      .def("__repr__", [](const Model& x) { return "<diffeocert.Model " + x.map->kind() + " '" + x.path + "'>"; });

  m.def("load_model", &LoadModel, py::arg("path"), "Load a BiLipNet .safetensors file (or 'shear').");
  m.def("certify", &Certify, py::arg("model"), py::arg("property") = py::none(), py::arg("safe_set") = py::none(),
        py::arg("center_point") = py::none(), py::arg("center") = py::none(), py::arg("radius") = py::none(),
        py::arg("input_scale") = py::none(), py::arg("input_offset") = py::none(), py::arg("lambda_") = py::none(),
        py::arg("method") = py::none(), py::arg("tolerance") = py::none(), py::arg("data") = py::none(),
        py::arg("goals") = py::none(), py::arg("units") = py::none(), py::arg("min_coverage") = py::none(),
        py::arg("max_velocity") = py::none(), py::arg("max_kappa") = py::none(), py::arg("min_sigma") = py::none(),
        py::arg("threads") = 0, py::arg("search") = true, py::arg("coverage") = true, py::arg("local_bounds") = true,
        py::arg("figures") = py::none(), py::arg("json") = "", py::arg("html") = "", py::arg("junit") = "",
        py::arg("markdown") = "", py::arg("figures_dir") = "", py::arg("progress") = nullptr);
  m.def("plan", &Plan, py::arg("certificate") = py::none(), py::arg("model") = py::none(),
        py::arg("scenario") = py::none(), py::arg("safe_set") = py::none(), py::arg("start") = py::none(),
        py::arg("goal") = py::none(), py::arg("starts") = py::none(), py::arg("goals") = py::none(),
        py::arg("goal_path") = py::none(), py::arg("center") = py::none(), py::arg("radius") = py::none(),
        py::arg("flow") = "natural-gradient", py::arg("lambda_") = py::none(), py::arg("t_final") = py::none(),
        py::arg("samples") = py::none(), py::arg("arrival_tolerance") = py::none(), py::arg("goal_speed_bound") = 0.0,
        py::arg("closed_loop") = false, py::arg("skip_outside") = false, py::arg("compare_gradient_flow") = false,
        py::arg("cold_inverse") = false, py::arg("input_scale") = py::none(), py::arg("input_offset") = py::none(),
        py::arg("reproducible") = false, py::arg("threads") = 0, py::arg("json") = "", py::arg("csv") = "",
        py::arg("svg") = "", py::arg("speed_limit") = py::none(), py::arg("on_note") = py::none(),
        "Trajectories from starts to goals, as `diffeocert plan` (the same JSON, schema diffeocert.plan/1).");
  m.def("train", &Train, py::arg("config") = py::none(), py::arg("out") = "model.safetensors",
        py::arg("safe_set") = py::none(), py::arg("goal") = py::none(), py::arg("robot_radius") = py::none(),
        py::arg("sphere_world") = false, py::arg("data") = py::none(), py::arg("epochs") = py::none(),
        py::arg("seed") = py::none(), py::arg("threads") = py::none(), py::arg("log") = py::none(),
        py::arg("report") = py::none(), py::arg("progress") = nullptr);
  m.def(
      "render_html", [](const py::object& c) { return reports::RenderHtml(FromPython(c)); }, py::arg("certificate"));
  m.def(
      "render_markdown", [](const py::object& c) { return reports::RenderMarkdown(FromPython(c)); },
      py::arg("certificate"));
  m.def(
      "render_junit", [](const py::object& c) { return reports::RenderJunit(FromPython(c)); }, py::arg("certificate"));
}
