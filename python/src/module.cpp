// The _dexsynth extension: the helpers of common.h and the module definition. Bad input (InputError,
// std::invalid_argument) is raised as dexsynth.InputError, a ValueError, with the C++ message.

#include <stdexcept>

#include "common.h"

namespace dexsynth::python {

std::string shape_text(const py::array& array) {
  std::ostringstream text;
  text << "(";
  for (py::ssize_t d = 0; d < array.ndim(); ++d) text << (d ? ", " : "") << array.shape(d);
  text << (array.ndim() == 1 ? ",)" : ")");
  return text.str();
}

void require_finite(const double* values, Eigen::Index rows, Eigen::Index cols, const std::string& name) {
  for (Eigen::Index i = 0; i < rows * cols; ++i) {
    if (std::isfinite(values[i])) continue;
    std::ostringstream message;
    message << name << ": entry ";
    if (cols > 1)
      message << "[" << i / cols << ", " << i % cols << "]";
    else
      message << "[" << i << "]";
    message << " is " << values[i] << " (every entry must be finite)";
    throw InputError(message.str());
  }
}

namespace {

DoubleArray as_double_array(const py::handle& object, const std::string& name) {
  if (object.is_none()) throw InputError(name + ": expected an array of numbers, got None");
  try {
    return DoubleArray::ensure(object);
  } catch (const py::error_already_set&) {
  }
  throw InputError(name + ": expected an array of numbers, got " +
                   py::str(py::type::handle_of(object).attr("__name__")).cast<std::string>());
}

}  // namespace

VectorArg vector_arg(const py::handle& object, const std::string& name, Eigen::Index size) {
  DoubleArray array = as_double_array(object, name);
  if (!array) throw InputError(name + ": expected an array of numbers");
  if (array.ndim() != 1 || (size >= 0 && array.shape(0) != size))
    throw InputError(name + ": expected shape (" + (size >= 0 ? std::to_string(size) : std::string("n")) +
                     ",), got " + shape_text(array));
  require_finite(array.data(), array.shape(0), 1, name);
  return {std::move(array)};
}

MatrixArg matrix_arg(const py::handle& object, const std::string& name, Eigen::Index rows, Eigen::Index cols,
                     bool allow_1d, bool finite) {
  DoubleArray array = as_double_array(object, name);
  if (!array) throw InputError(name + ": expected an array of numbers");
  const auto dim = [](Eigen::Index n, const char* letter) {
    return n >= 0 ? std::to_string(n) : std::string(letter);
  };
  const std::string wanted = "(" + dim(rows, "n") + ", " + dim(cols, "m") + ")";
  MatrixArg result;
  if (allow_1d && array.ndim() == 1) {
    if (cols >= 0 && array.shape(0) != cols)
      throw InputError(name + ": expected shape " + wanted + " or (" + dim(cols, "m") + ",), got " +
                       shape_text(array));
    result.was_1d = true;
    array = array.reshape({py::ssize_t(1), array.shape(0)});
  } else if (array.ndim() != 2 || (rows >= 0 && array.shape(0) != rows) ||
             (cols >= 0 && array.shape(1) != cols)) {
    throw InputError(name + ": expected shape " + wanted + (allow_1d ? " or (" + dim(cols, "m") + ",)" : "") +
                     ", got " + shape_text(array));
  }
  if (finite) require_finite(array.data(), array.shape(0), array.shape(1), name);
  result.array = std::move(array);
  return result;
}

Eigen::VectorXd full_configuration(const HandModel& hand, const py::handle& object, const std::string& name) {
  const VectorArg q = vector_arg(object, name, -1);
  if (q.array.shape(0) == hand.num_full()) return q.vector();
  if (q.array.shape(0) == hand.num_independent()) return hand.full_from_independent(q.vector());
  throw InputError(name + ": hand '" + hand.name() + "' needs " + std::to_string(hand.num_full()) +
                   " full (or " + std::to_string(hand.num_independent()) + " independent) values, got shape " +
                   shape_text(q.array));
}

Eigen::MatrixXd full_configurations(const HandModel& hand, const py::handle& object, const std::string& name,
                                    bool* was_1d) {
  const MatrixArg q = matrix_arg(object, name, -1, hand.num_full(), true);
  if (was_1d) *was_1d = q.was_1d;
  return q.matrix();
}

void apply_kwargs(py::object target, const py::dict& kwargs, const std::string& where) {
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key);
    if (name.empty() || name[0] == '_' || !py::hasattr(target, name.c_str())) {
      std::string known;
      for (const py::handle& attribute : py::module_::import("builtins").attr("dir")(target)) {
        const std::string text = py::str(attribute);
        if (text.empty() || text[0] == '_') continue;
        known += (known.empty() ? "" : ", ") + text;
      }
      throw py::type_error(where + ": unknown option '" + name + "' (options: " + known + ")");
    }
    py::object current = target.attr(name.c_str());
    if (py::isinstance<py::dict>(value) && py::hasattr(py::type::handle_of(current), "__dexsynth_options__")) {
      apply_kwargs(current, py::reinterpret_borrow<py::dict>(value), where + " " + name);
      target.attr(name.c_str()) = current;  // by-value members (std::optional) are copies
    } else {
      target.attr(name.c_str()) = value;
    }
  }
}

}  // namespace dexsynth::python

PYBIND11_MODULE(_dexsynth, m) {
  namespace py = pybind11;
  using namespace dexsynth::python;
  m.doc() =
      "dexsynth: grasp synthesis for multi-fingered hands (the C++ libraries of dexsynth, bound with "
      "pybind11). Arrays are float64 numpy arrays; configurations are full joint vectors (6 virtual base "
      "joints first) unless a name says otherwise. Long calls release the GIL.";
  // Bad input: a ValueError subclass carrying the C++ message (which names the field).
  static py::exception<dexsynth::InputError> input_error(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr pointer) {
    try {
      if (pointer) std::rethrow_exception(pointer);
    } catch (const dexsynth::InputError& error) {
      PyErr_SetString(input_error.ptr(), error.what());
    } catch (const std::invalid_argument& error) {
      PyErr_SetString(input_error.ptr(), error.what());
    }
  });
  m.attr("__version__") = DEXSYNTH_VERSION;
  register_options(m);
  register_hand(m);
  register_object(m);
  register_energies(m);
  register_synthesis(m);
  register_refine(m);
  register_sim(m);
  register_io(m);
}
