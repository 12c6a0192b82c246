// Files: grasp files (io/grasp_file.h), the grasp file of `generate` / `refine` (synthesis_table), generic
// HDF5 tables (results files, datasets) and D(R,O) matrix files.

#include "common.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/io/grasp_file.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/solver/options_json.h"

namespace dexsynth::python {
namespace {

py::object array_to_numpy(const Array& array) {
  std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(array.rows)};
  if (array.rank == 2) shape.push_back(static_cast<py::ssize_t>(array.cols));
  return std::visit(
      [&](const auto& values) -> py::object {
        using T = typename std::decay_t<decltype(values)>::value_type;
        if constexpr (std::is_same_v<T, std::string>) {
          py::list out;
          for (const std::string& value : values) out.append(py::str(value));
          return out;
        } else if constexpr (std::is_same_v<T, std::uint8_t>) {
          py::array_t<std::uint8_t> out(shape);
          std::copy(values.begin(), values.end(), out.mutable_data());
          return out;
        } else {
          py::array_t<T> out(shape);
          std::copy(values.begin(), values.end(), out.mutable_data());
          return out;
        }
      },
      array.values);
}

}  // namespace

void register_io(py::module_& m) {
  py::class_<GraspSet>(m, "GraspSet", "The grasps a grasp file holds.")
      .def(py::init(
               [](py::object q, std::vector<std::string> joint_names, std::string hand, std::string object) {
                 GraspSet set;
                 set.q = matrix_arg(q, "q", -1, static_cast<Eigen::Index>(joint_names.size()), true).matrix();
                 set.joint_names = std::move(joint_names);
                 set.hand = std::move(hand);
                 set.object = std::move(object);
                 return set;
               }),
           py::arg("q"), py::arg("joint_names"), py::arg("hand") = "", py::arg("object") = "")
      .def_readwrite("q", &GraspSet::q, "(n, num_full)")
      .def_readwrite("joint_names", &GraspSet::joint_names)
      .def_readwrite("hand", &GraspSet::hand)
      .def_readwrite("object", &GraspSet::object)
      .def_readwrite("q_pregrasp", &GraspSet::q_pregrasp, "(n, num_full) or empty: each grasp's pre-grasp")
      .def_readwrite("q_squeeze", &GraspSet::q_squeeze, "(n, num_full) or empty: each grasp's squeeze")
      .def("__len__", [](const GraspSet& self) { return self.q.rows(); });

  m.def(
      "read_grasp_file",
      [](const std::filesystem::path& path) {
        py::gil_scoped_release release;
        return read_grasp_file(path);
      },
      py::arg("path"),
      "Reads `q`, `joint_names` (and `hand`, `object`) of a grasp file. ValueError names the file and "
      "dataset.");
  m.def(
      "write_grasp_file",
      [](const std::filesystem::path& path, const GraspSet& grasps) {
        py::gil_scoped_release release;
        write_grasp_file(path, grasps);
      },
      py::arg("path"), py::arg("grasps"), "Writes `q`, `joint_names`, `hand` and `object`.");
  m.def(
      "check_joint_names",
      [](const GraspSet& grasps, const HandModel& hand, const std::string& where) {
        check_joint_names(grasps, hand, where);
      },
      py::arg("grasps"), py::arg("hand"), py::arg("where") = "grasps",
      "ValueError unless the file's joint names are the hand's q_full names.");
  m.def(
      "write_grasps",
      [](const std::filesystem::path& path, const HandModel& hand, py::object result,
         const std::string& object, py::object options) {
        const SynthesisResult synthesis = py::isinstance<dro::RefineResult>(result)
                                              ? result.cast<const dro::RefineResult&>().as_synthesis_result()
                                              : result.cast<SynthesisResult>();
        Table table = synthesis_table(hand, synthesis);
        if (!object.empty()) table.set_attribute("object", object);
        if (!options.is_none())
          table.set_attribute("options", synthesis_options_json(options.cast<SynthesisOptions>()));
        py::gil_scoped_release release;
        write_table(path, table);
      },
      py::arg("path"), py::arg("hand"), py::arg("result"), py::arg("object") = "",
      py::arg("options") = py::none(),
      "Writes a SynthesisResult or RefineResult in the grasp file format of `dexsynth generate` (q, seed, "
      "energy, energy terms, solver summary, contacts; docs/FORMAT.md), atomically.");
  m.def(
      "read_table",
      [](const std::filesystem::path& path) {
        Table table;
        {
          py::gil_scoped_release release;
          table = read_table(path);
        }
        py::dict arrays, attributes;
        for (const auto& [name, array] : table.arrays) arrays[py::str(name)] = array_to_numpy(array);
        for (const auto& [name, value] : table.string_attributes) {
          if (value.scalar && value.values.size() == 1)
            attributes[py::str(name)] = value.values[0];
          else
            attributes[py::str(name)] = value.values;
        }
        for (const auto& [name, value] : table.number_attributes) attributes[py::str(name)] = value;
        return py::make_tuple(arrays, attributes);
      },
      py::arg("path"),
      "Every dataset and root attribute of an HDF5 file (a grasp, results or dataset file): (arrays, "
      "attributes), datasets as numpy arrays (strings as lists) by their full names ('paper/success').");

  py::class_<dro::MatrixSet>(m, "MatrixSet", "A batch of D(R,O) matrices with their object clouds.")
      .def(py::init<>())
      .def_readwrite("distances", &dro::MatrixSet::distances)
      .def_readwrite("object_W", &dro::MatrixSet::object_W)
      .def_readwrite("rows", &dro::MatrixSet::rows)
      .def_readwrite("q", &dro::MatrixSet::q)
      .def_readwrite("joint_names", &dro::MatrixSet::joint_names)
      .def_readwrite("hand", &dro::MatrixSet::hand)
      .def_readwrite("object", &dro::MatrixSet::object)
      .def_readwrite("float32", &dro::MatrixSet::float32);
  m.def(
      "read_matrices",
      [](const std::filesystem::path& path, const std::string& object_cloud) {
        py::gil_scoped_release release;
        return dro::read_matrices(path, std::filesystem::path(object_cloud));
      },
      py::arg("path"), py::arg("object_cloud") = "",
      "Reads a D(R,O) matrix file (.h5, or .npy with object_cloud: the object points' .npy; default "
      "beside).");
  m.def("write_matrices", &dro::write_matrices, py::arg("path"), py::arg("matrices"),
        py::call_guard<py::gil_scoped_release>(), "Writes a D(R,O) matrix file (.h5 or .npy), atomically.");
}

}  // namespace dexsynth::python
