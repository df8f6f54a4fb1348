#include "python/src/options.h"

#include <Python.h>

#include <climits>
#include <cmath>
#include <limits>

#include "ceres_ik/relaxation.h"
#include "pybind11/stl.h"
#include "sdp/solver.h"

namespace py = pybind11;

namespace ceres_ik {
namespace python {
namespace {

std::string TypeName(py::handle value) {
  return py::str(py::type::handle_of(value).attr("__name__"));
}

bool IsBool(py::handle value) {
  return PyBool_Check(value.ptr()) ||
         TypeName(value) == "bool_";  // numpy.bool_
}

// An integer-valued Python object (int, numpy integer), not a bool.
bool ToLongLong(py::handle value, long long* out, std::string* reason) {
  if (IsBool(value) || !PyIndex_Check(value.ptr())) {
    *reason = "must be an int (got " + TypeName(value) + ")";
    return false;
  }
  int overflow = 0;
  py::object index =
      py::reinterpret_steal<py::object>(PyNumber_Index(value.ptr()));
  if (!index) throw py::error_already_set();
  *out = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
  if (overflow != 0) {
    *reason = "is out of range";
    return false;
  }
  return true;
}

}  // namespace

void OptionTable::Double(const std::string& name, double* target) {
  Field f;
  f.set = [target](py::handle value, std::string* reason) {
    if (IsBool(value) || PyUnicode_Check(value.ptr()) ||
        !(PyFloat_Check(value.ptr()) || PyIndex_Check(value.ptr()) ||
          TypeName(value).find("float") == 0)) {
      *reason = "must be a number (got " + TypeName(value) + ")";
      return false;
    }
    *target = value.cast<double>();
    return true;
  };
  f.get = [target]() { return py::float_(*target); };
  fields_[name] = f;
}

void OptionTable::Int(const std::string& name, int* target) {
  Field f;
  f.set = [target](py::handle value, std::string* reason) {
    long long v = 0;
    if (!ToLongLong(value, &v, reason)) return false;
    if (v < INT_MIN || v > INT_MAX) {
      *reason = "is out of range";
      return false;
    }
    *target = static_cast<int>(v);
    return true;
  };
  f.get = [target]() { return py::int_(*target); };
  fields_[name] = f;
}

void OptionTable::UInt64(const std::string& name, uint64_t* target) {
  Field f;
  f.set = [target](py::handle value, std::string* reason) {
    long long v = 0;
    if (!ToLongLong(value, &v, reason)) return false;
    if (v < 0) {
      *reason = "must be >= 0";
      return false;
    }
    *target = static_cast<uint64_t>(v);
    return true;
  };
  f.get = [target]() { return py::int_(*target); };
  fields_[name] = f;
}

void OptionTable::UInt(const std::string& name, unsigned int* target) {
  Field f;
  f.set = [target](py::handle value, std::string* reason) {
    long long v = 0;
    if (!ToLongLong(value, &v, reason)) return false;
    if (v < 0 || v > UINT_MAX) {
      *reason = "must be in [0, " + std::to_string(UINT_MAX) + "]";
      return false;
    }
    *target = static_cast<unsigned int>(v);
    return true;
  };
  f.get = [target]() { return py::int_(*target); };
  fields_[name] = f;
}

void OptionTable::Bool(const std::string& name, bool* target) {
  Field f;
  f.set = [target](py::handle value, std::string* reason) {
    if (!IsBool(value)) {
      *reason = "must be a bool (got " + TypeName(value) + ")";
      return false;
    }
    *target = value.cast<bool>();
    return true;
  };
  f.get = [target]() { return py::bool_(*target); };
  fields_[name] = f;
}

void OptionTable::IntList(const std::string& name, std::vector<int>* target) {
  Field f;
  f.set = [target](py::handle value, std::string* reason) {
    std::vector<int> list;
    if (!value.is_none()) {
      if (PyUnicode_Check(value.ptr()) ||
          !py::isinstance<py::iterable>(value)) {
        *reason =
            "must be a list of ints or None (got " + TypeName(value) + ")";
        return false;
      }
      for (py::handle item : value) {
        long long v = 0;
        if (!ToLongLong(item, &v, reason) || v < INT_MIN || v > INT_MAX) {
          *reason = "must be a list of ints (an item " + *reason + ")";
          return false;
        }
        list.push_back(static_cast<int>(v));
      }
    }
    *target = list;
    return true;
  };
  f.get = [target]() { return py::cast(*target); };
  fields_[name] = f;
}

void OptionTable::AddEnum(const std::string& name,
                          std::vector<std::string> names,
                          std::function<void(int)> set,
                          std::function<int()> get) {
  Field f;
  f.set = [names, set](py::handle value, std::string* reason) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    if (!PyUnicode_Check(value.ptr())) {
      *reason = "must be one of " + list + " (got " + TypeName(value) + ")";
      return false;
    }
    const std::string text = value.cast<std::string>();
    for (size_t k = 0; k < names.size(); ++k) {
      if (names[k] == text) {
        set(static_cast<int>(k));
        return true;
      }
    }
    *reason = "must be one of " + list + " (got '" + text + "')";
    return false;
  };
  f.get = [names, get]() { return py::str(names[get()]); };
  fields_[name] = f;
}

template <typename E>
void OptionTable::Enum(const std::string& name, E* target,
                       const std::vector<std::pair<std::string, E>>& names) {
  std::vector<std::string> strings;
  for (const auto& n : names) strings.push_back(n.first);
  AddEnum(
      name, strings, [target, names](int k) { *target = names[k].second; },
      [target, names]() {
        for (size_t k = 0; k < names.size(); ++k) {
          if (names[k].second == *target) return static_cast<int>(k);
        }
        return 0;
      });
}

void OptionTable::Nested(const std::string& name,
                         std::shared_ptr<OptionTable> table) {
  Field f;
  f.nested = table;
  f.get = [table]() { return py::object(table->ToDict()); };
  fields_[name] = f;
}

py::dict OptionTable::ToDict() const {
  py::dict out;
  for (const auto& field : fields_)
    out[py::str(field.first)] = field.second.get();
  return out;
}

namespace {

// The option (dotted name and repr of its value) after which the struct
// became, and stayed, invalid; empty while it is valid.
struct InvalidSince {
  std::string name;
  std::string value;
};

void ApplyOptionValues(const OptionTable& table, const py::dict& kwargs,
                       const std::function<bool(std::string*)>& is_valid,
                       const std::string& context, const std::string& prefix,
                       InvalidSince* invalid_since) {
  for (const auto& item : kwargs) {
    const std::string name = py::str(item.first);
    const std::string dotted = prefix + name;
    const auto it = table.fields().find(name);
    if (it == table.fields().end()) {
      std::string known;
      for (const auto& f : table.fields()) {
        known += (known.empty() ? "" : ", ") + f.first;
      }
      throw py::value_error(
          "unknown option '" + dotted + "' for " + context + " (options" +
          (prefix.empty() ? "" : " of " + prefix.substr(0, prefix.size() - 1)) +
          ": " + known + ")");
    }
    const OptionTable::Field& field = it->second;
    if (field.nested) {
      if (!py::isinstance<py::dict>(item.second)) {
        throw py::value_error("option '" + dotted +
                              "' must be a dict of its fields (got " +
                              TypeName(item.second) + ")");
      }
      ApplyOptionValues(*field.nested,
                        py::reinterpret_borrow<py::dict>(item.second), is_valid,
                        context, dotted + ".", invalid_since);
      continue;
    }
    std::string reason;
    if (!field.set(item.second, &reason)) {
      throw py::value_error("option '" + dotted + "' " + reason);
    }
    std::string error;
    if (is_valid(&error)) {
      *invalid_since = InvalidSince();
    } else if (invalid_since->name.empty()) {
      *invalid_since = {dotted, std::string(py::repr(item.second))};
    }
  }
}

}  // namespace

void ApplyOptions(const OptionTable& table, const py::dict& kwargs,
                  const std::function<bool(std::string*)>& is_valid,
                  const std::string& context, const std::string& prefix) {
  InvalidSince invalid_since;
  ApplyOptionValues(table, kwargs, is_valid, context, prefix, &invalid_since);
  // The whole set is checked, so options that only go together (e.g.
  // local_method='lbfgs' with hard_limits=False) do so in any order.
  std::string error;
  if (is_valid(&error)) return;
  if (invalid_since.name.empty()) {
    throw py::value_error("invalid options for " + context + ": " + error);
  }
  throw py::value_error("invalid option '" + invalid_since.name +
                        "' = " + invalid_since.value + ": " + error);
}

namespace {

std::shared_ptr<OptionTable> SdpSolverTable(sdp::Solver::Options* o) {
  auto t = std::make_shared<OptionTable>();
  t->Double("feasibility_tolerance", &o->feasibility_tolerance);
  t->Double("gap_tolerance", &o->gap_tolerance);
  t->Double("certificate_tolerance", &o->certificate_tolerance);
  t->Double("gradient_tolerance", &o->gradient_tolerance);
  t->Int("max_inner_iterations", &o->max_inner_iterations);
  using sdp::ConstraintMethod;
  using sdp::InnerSolverType;
  std::vector<std::pair<std::string, InnerSolverType>> inner;
  for (InnerSolverType v :
       {InnerSolverType::kAutomatic, InnerSolverType::kTrustRegion,
        InnerSolverType::kLbfgs}) {
    inner.emplace_back(sdp::InnerSolverTypeToString(v), v);
  }
  t->Enum("inner_solver", &o->inner_solver, inner);
  t->Int("lbfgs_memory", &o->lbfgs_memory);
  std::vector<std::pair<std::string, ConstraintMethod>> constraint;
  for (ConstraintMethod v :
       {ConstraintMethod::kAutomatic, ConstraintMethod::kAugmentedLagrangian,
        ConstraintMethod::kManifold}) {
    constraint.emplace_back(sdp::ConstraintMethodToString(v), v);
  }
  t->Enum("constraint_method", &o->constraint_method, constraint);
  t->Int("manifold_max_constraints", &o->manifold_max_constraints);
  t->Bool("preconditioner", &o->preconditioner);
  t->Double("preconditioner_curvature", &o->preconditioner_curvature);
  t->Int("preconditioner_refresh", &o->preconditioner_refresh);
  t->Int("preconditioner_min_cg_iterations",
         &o->preconditioner_min_cg_iterations);
  t->Double("cg_relative_tolerance", &o->cg_relative_tolerance);
  t->Int("stall_window", &o->stall_window);
  t->Double("stall_fraction", &o->stall_fraction);
  t->Int("max_outer_iterations", &o->max_outer_iterations);
  t->Int("max_iterations", &o->max_iterations);
  t->Double("max_time_seconds", &o->max_time_seconds);
  t->Int("initial_rank", &o->initial_rank);
  t->Int("rank_increment", &o->rank_increment);
  t->Int("max_rank", &o->max_rank);
  t->Double("initial_penalty", &o->initial_penalty);
  t->Double("penalty_growth", &o->penalty_growth);
  t->Double("max_penalty", &o->max_penalty);
  t->Bool("warm_start", &o->warm_start);
  t->UInt("seed", &o->seed);
  t->Double("boundary_multiplier", &o->boundary_multiplier);
  t->Bool("kkt_newton", &o->kkt_newton);
  t->Double("kkt_newton_infeasibility", &o->kkt_newton_infeasibility);
  t->Int("max_kkt_iterations", &o->max_kkt_iterations);
  t->Int("dense_eigen_max_size", &o->dense_eigen_max_size);
  t->Int("verbosity", &o->verbosity);
  t->Int("callback_inner_interval", &o->callback_inner_interval);
  t->Bool("certify_after_callback_stop", &o->certify_after_callback_stop);
  return t;
}

std::shared_ptr<OptionTable> RelaxationTable(RelaxationOptions* o) {
  auto t = std::make_shared<OptionTable>();
  std::vector<std::pair<std::string, RotationCuts>> cuts;
  for (RotationCuts v :
       {RotationCuts::kNone, RotationCuts::kRoot, RotationCuts::kAll}) {
    cuts.emplace_back(RotationCutsToString(v), v);
  }
  t->Enum("rotation_cuts", &o->rotation_cuts, cuts);
  t->Double("length_scale_mm", &o->length_scale_mm);
  t->Double("axis_alignment_tolerance", &o->axis_alignment_tolerance);
  return t;
}

}  // namespace

std::shared_ptr<OptionTable> SdpIkOptionTable(SdpIkProblem::Options* o) {
  auto t = std::make_shared<OptionTable>();
  t->Nested("relaxation", RelaxationTable(&o->relaxation));
  t->Nested("sdp", SdpSolverTable(&o->sdp));
  t->Bool("warm_start", &o->warm_start);
  t->IntList("early_stop_iterations", &o->early_stop_iterations);
  t->Int("early_stop_candidates", &o->early_stop_candidates);
  t->Int("early_stop_redraws", &o->early_stop_redraws);
  t->Double("early_stop_redraw_relative", &o->early_stop_redraw_relative);
  t->Bool("refine_all_candidates", &o->refine_all_candidates);
  t->Double("refinement_penalty_relative", &o->refinement_penalty_relative);
  t->Int("max_refinement_iterations", &o->max_refinement_iterations);
  t->Double("limit_weight", &o->limit_weight);
  t->Int("fallback_random_starts", &o->fallback_random_starts);
  t->Int("fallback_patience", &o->fallback_patience);
  t->Double("fallback_perturbation_rad", &o->fallback_perturbation_rad);
  t->UInt64("seed", &o->seed);
  t->Double("gap_tolerance_relative", &o->gap_tolerance_relative);
  return t;
}

std::shared_ptr<OptionTable> LocalOptionTable(LocalIkSolver::Options* o) {
  auto t = std::make_shared<OptionTable>();
  std::vector<std::pair<std::string, LocalMethod>> methods;
  for (LocalMethod v :
       {LocalMethod::kLevenbergMarquardt, LocalMethod::kDogleg,
        LocalMethod::kSteepestDescent, LocalMethod::kNonlinearConjugateGradient,
        LocalMethod::kLbfgs, LocalMethod::kBfgs}) {
    methods.emplace_back(LocalMethodToString(v), v);
  }
  t->Enum("local_method", &o->method, methods);
  t->Enum<FkJacobian>("jacobian", &o->jacobian,
                      {{"autodiff", FkJacobian::kAutoDiff},
                       {"analytic", FkJacobian::kAnalytic}});
  t->Double("limit_weight", &o->limit_weight);
  t->Bool("hard_limits", &o->hard_limits);
  t->Int("max_iterations", &o->max_iterations);
  t->Double("max_time_seconds", &o->max_time_seconds);
  t->Double("function_tolerance", &o->function_tolerance);
  t->Double("gradient_tolerance", &o->gradient_tolerance);
  t->Double("parameter_tolerance", &o->parameter_tolerance);
  t->Int("num_starts", &o->num_starts);
  t->UInt64("seed", &o->seed);
  t->Double("exact_fit_tolerance_mm", &o->exact_fit_tolerance_mm);
  return t;
}

std::shared_ptr<OptionTable> SequenceOptionTable(SequenceSolver::Options* o) {
  auto t = std::make_shared<OptionTable>();
  t->Nested("local", LocalOptionTable(&o->local));
  t->Nested("sdp", SdpIkOptionTable(&o->sdp));
  t->Bool("sdp_every_frame", &o->sdp_every_frame);
  t->Double("reseed_absolute_mm", &o->reseed_absolute_mm);
  t->Double("reseed_median_factor", &o->reseed_median_factor);
  t->Int("reseed_median_window", &o->reseed_median_window);
  t->Int("chunk_size", &o->chunk_size);
  t->Int("num_threads", &o->num_threads);
  t->Double("exact_fit_tolerance_mm", &o->exact_fit_tolerance_mm);
  return t;
}

}  // namespace python
}  // namespace ceres_ik
