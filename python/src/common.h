#pragma once
// Helpers shared by the binding files: numpy arrays in (shape and finiteness checked, errors naming the
// argument), option structs filled from keyword arguments, and the per-theme registration functions.

#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <Eigen/Core>

#include "dexsynth/core/error.h"
#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/kinematics/hand_model.h"

namespace dexsynth::python {

namespace py = pybind11;

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
/// A C-contiguous float64 array (numpy converts other dtypes and layouts once; float64 C arrays pass as is).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// "(3, 5)" for an array's shape.
std::string shape_text(const py::array& array);

/// Throws InputError (ValueError in Python) naming `name` unless every entry is finite.
void require_finite(const double* values, Eigen::Index rows, Eigen::Index cols, const std::string& name);

/// A 1-D array of `size` finite values (size < 0: any), viewed without a copy (the returned array keeps
/// the data alive; read it through vector()).
struct VectorArg {
  DoubleArray array;
  Eigen::Map<const Eigen::VectorXd> vector() const {
    return Eigen::Map<const Eigen::VectorXd>(array.data(), array.size());
  }
};
VectorArg vector_arg(const py::handle& object, const std::string& name, Eigen::Index size);

/// A 2-D array rows x cols (either < 0: any), viewed without a copy as row-major; with `allow_1d` a 1-D
/// array of cols values is one row. `finite`: NaN and infinities are refused.
struct MatrixArg {
  DoubleArray array;
  bool was_1d = false;
  Eigen::Map<const RowMatrixXd> matrix() const {
    return Eigen::Map<const RowMatrixXd>(array.data(), array.shape(0), array.ndim() == 2 ? array.shape(1) : 1);
  }
  Eigen::Index rows() const { return array.shape(0); }
};
MatrixArg matrix_arg(const py::handle& object, const std::string& name, Eigen::Index rows, Eigen::Index cols,
                     bool allow_1d = false, bool finite = true);

/// A configuration argument of `hand`: a full vector (num_full) or an independent one (num_independent),
/// returned as the full vector.
Eigen::VectorXd full_configuration(const HandModel& hand, const py::handle& object, const std::string& name);
/// n x num_full from an (n, num_full) array, or one row from a 1-D array; `was_1d` reports which.
Eigen::MatrixXd full_configurations(const HandModel& hand, const py::handle& object, const std::string& name,
                                    bool* was_1d = nullptr);

/// Sets the attributes named in `kwargs` on `target` (a bound option struct). A dict given for an attribute
/// that is itself a bound struct fills that struct the same way. Unknown names raise TypeError listing the
/// known ones; `where` names the call in messages.
void apply_kwargs(py::object target, const py::dict& kwargs, const std::string& where);

/// A copy of `options` (None: the default-constructed T) with `kwargs` applied.
template <typename T>
T options_from(const py::object& options, const py::dict& kwargs, const std::string& where) {
  T result = options.is_none() ? T{} : options.cast<T>();
  if (kwargs.size() > 0) {
    py::object view = py::cast(&result, py::return_value_policy::reference);
    apply_kwargs(view, kwargs, where);
  }
  return result;
}

/// The Python Object: what synthesis reads (model, field, surface samples) and the source it came from,
/// for the simulator's convex pieces.
struct PyObject {
  std::string source;
  std::string distance;
  std::uint64_t seed = 0;
  SynthesisTarget target;
};
using HandPtr = std::shared_ptr<const HandModel>;
using ObjectPtr = std::shared_ptr<const PyObject>;

void register_hand(py::module_& m);
void register_object(py::module_& m);
void register_options(py::module_& m);
void register_energies(py::module_& m);
void register_synthesis(py::module_& m);
void register_refine(py::module_& m);
void register_sim(py::module_& m);
void register_io(py::module_& m);

}  // namespace dexsynth::python
