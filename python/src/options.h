// Keyword options of the Python module, by the library's field names.
//
//   ceres_ik.solve(skeleton, positions, limit_weight=50.0,
//                  sdp={"max_iterations": 200}, relaxation={"rotation_cuts":
//                  "all"})
//
// sets SdpIkProblem::Options::limit_weight, ::sdp.max_iterations and
// ::relaxation.rotation_cuts. A nested options struct is a dict under the
// member's name. Every value is type-checked (a float for an int field, a
// str for a number, a bool for a number are errors) and, after it is set,
// the whole struct's IsValid() runs, so an out-of-range value is reported
// under the name it was given; both raise ValueError naming the option.
#ifndef CERES_IK_PYTHON_OPTIONS_H_
#define CERES_IK_PYTHON_OPTIONS_H_

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "ceres_ik/local_ik.h"
#include "ceres_ik/sdp_ik_problem.h"
#include "ceres_ik/sequence_solver.h"
#include "pybind11/pybind11.h"

namespace ceres_ik {
namespace python {

// Setters and getters of one options struct's fields by name.
class OptionTable {
 public:
  struct Field {
    // Converts and stores `value`; false with a reason (no field name).
    std::function<bool(pybind11::handle value, std::string* reason)> set;
    std::function<pybind11::object()> get;
    // Set for a nested struct: its own table.
    std::shared_ptr<OptionTable> nested;
  };

  void Double(const std::string& name, double* target);
  void Int(const std::string& name, int* target);
  void UInt64(const std::string& name, uint64_t* target);
  void UInt(const std::string& name, unsigned int* target);
  void Bool(const std::string& name, bool* target);
  // A list of ints; None or an empty list give the empty vector.
  void IntList(const std::string& name, std::vector<int>* target);
  // One of `names` (the library's ToString strings).
  template <typename Enum>
  void Enum(const std::string& name, Enum* target,
            const std::vector<std::pair<std::string, Enum>>& names);
  void Nested(const std::string& name, std::shared_ptr<OptionTable> table);

  const std::map<std::string, Field>& fields() const { return fields_; }
  // {name: value} of the current values, nested structs as dicts.
  pybind11::dict ToDict() const;

 private:
  void AddEnum(const std::string& name, std::vector<std::string> names,
               std::function<void(int)> set, std::function<int()> get);
  std::map<std::string, Field> fields_;
};

// Applies `kwargs` through `table`, then `is_valid` checks the whole struct
// (so options that only go together may come in any order). Throws
// pybind11::value_error naming the (dotted) option on an unknown name, a
// wrong type or an invalid value (the option after which the struct became
// and stayed invalid). `context` names the method in messages ("sdp_ik").
void ApplyOptions(const OptionTable& table, const pybind11::dict& kwargs,
                  const std::function<bool(std::string*)>& is_valid,
                  const std::string& context, const std::string& prefix = "");

// The tables of the library's options structs, bound to `options`.
std::shared_ptr<OptionTable> SdpIkOptionTable(SdpIkProblem::Options* options);
// LocalIkSolver::Options; its `method` is named `local_method` (the solve()
// argument `method` picks the solver, as ik_tool's --method and
// --local_method).
std::shared_ptr<OptionTable> LocalOptionTable(LocalIkSolver::Options* options);
std::shared_ptr<OptionTable> SequenceOptionTable(
    SequenceSolver::Options* options);

}  // namespace python
}  // namespace ceres_ik

#endif  // CERES_IK_PYTHON_OPTIONS_H_
