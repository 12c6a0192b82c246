// dexsynth.Hand: a HandModel from a URDF, its joints, limits and point cloud, forward kinematics and
// Jacobians (single and batched).

#include <Eigen/Geometry>

#include "common.h"
#include "dexsynth/kinematics/forward_kinematics.h"

namespace dexsynth::python {
namespace {

int link_index(const HandModel& hand, const py::handle& link) {
  if (py::isinstance<py::str>(link)) {
    const std::string name = link.cast<std::string>();
    const int index = hand.find_link(name);
    if (index < 0) throw InputError("link: hand '" + hand.name() + "' has no link '" + name + "'");
    return index;
  }
  const int index = link.cast<int>();
  if (index < 0 || index >= hand.num_links())
    throw InputError("link: index " + std::to_string(index) + " is outside [0, " +
                     std::to_string(hand.num_links()) + ")");
  return index;
}

/// num_links x 4 x 4 homogeneous poses of every link.
py::array_t<double> poses_array(const HandData& data) {
  const py::ssize_t n = static_cast<py::ssize_t>(data.X_WL.size());
  py::array_t<double> out({n, py::ssize_t(4), py::ssize_t(4)});
  auto view = out.mutable_unchecked<3>();
  for (py::ssize_t l = 0; l < n; ++l) {
    const Eigen::Matrix4d X = data.X_WL[l].matrix();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) view(l, r, c) = X(r, c);
  }
  return out;
}

Coordinates parse_columns(const std::string& columns) {
  if (columns == "independent") return Coordinates::kIndependent;
  if (columns == "full") return Coordinates::kFull;
  throw InputError("columns: '" + columns + "' is not 'independent' or 'full'");
}

}  // namespace

void register_hand(py::module_& m) {
  py::class_<HandModel, std::shared_ptr<HandModel>> hand(
      m, "Hand",
      "A hand from its URDF (HandModel): six virtual base joints x, y, z, roll, pitch, yaw, then the URDF "
      "joints depth first. The full vector q_full holds every movable joint, mimic followers included; the "
      "independent vector q drops the followers. Immutable; safe to share between threads.");
  hand.def(py::init([](const std::filesystem::path& urdf, py::object options, py::kwargs kwargs) {
             const HandModelOptions parsed = options_from<HandModelOptions>(options, kwargs, "Hand");
             py::gil_scoped_release release;
             return std::make_shared<HandModel>(HandModel::from_urdf(urdf, parsed));
           }),
           py::arg("urdf"), py::arg("options") = py::none(),
           "Builds the model from a URDF file. Keyword arguments are HandModelOptions fields. Raises "
           "ValueError (InputError) naming the file and element for anything it cannot model.");
  hand.def_property_readonly("name", &HandModel::name)
      .def_property_readonly("source_path", &HandModel::source_path)
      .def_property_readonly("warnings", &HandModel::warnings)
      .def_property_readonly(
          "options", [](const HandModel& self) { return HandModelOptions(self.options()); },
          "The options it was built with (a copy).")
      .def_property_readonly("num_full", &HandModel::num_full, "Length of q_full (virtual joints included).")
      .def_property_readonly("num_independent", &HandModel::num_independent, "Length of q (no mimic followers).")
      .def_property_readonly("num_links", &HandModel::num_links)
      .def_property_readonly_static("num_virtual", [](py::object) { return HandModel::kNumVirtual; })
      .def_property_readonly("full_joint_names", &HandModel::full_joint_names)
      .def_property_readonly("independent_joint_names", &HandModel::independent_joint_names)
      .def_property_readonly("joint_names", &HandModel::full_joint_names, "The q_full names (full_joint_names).")
      .def_property_readonly("link_names",
                             [](const HandModel& self) {
                               std::vector<std::string> names;
                               for (const Link& link : self.links()) names.push_back(link.name);
                               return names;
                             })
      .def_property_readonly("base_link", &HandModel::base_link, "Index of the URDF root link.")
      .def("find_link", &HandModel::find_link, py::arg("name"), "Index of a link by name, or -1.")
      .def_property_readonly("full_lower", &HandModel::full_lower)
      .def_property_readonly("full_upper", &HandModel::full_upper)
      .def_property_readonly("independent_lower", &HandModel::independent_lower)
      .def_property_readonly("independent_upper", &HandModel::independent_upper)
      .def_property_readonly("lower", &HandModel::full_lower, "Lower limits of q_full.")
      .def_property_readonly("upper", &HandModel::full_upper, "Upper limits of q_full.")
      .def_property_readonly(
          "tip_links",
          [](const HandModel& self) {
            std::vector<std::string> names;
            for (const FingerTip& tip : self.finger_tips()) names.push_back(self.link(tip.tip_link).name);
            return names;
          },
          "The virtual fingertip links.")
      .def("canonical_configuration", &HandModel::canonical_full_configuration,
           "The paper's canonical q_full (virtual 0, joints at 0.75 lower + 0.25 upper).")
      .def(
          "full_from_independent",
          [](const HandModel& self, py::object q) {
            const VectorArg arg = vector_arg(q, "q", self.num_independent());
            return Eigen::VectorXd(self.full_from_independent(arg.vector()));
          },
          py::arg("q"), "q_full from q (mimic followers from their leaders).")
      .def(
          "independent_from_full",
          [](const HandModel& self, py::object q_full) {
            const VectorArg arg = vector_arg(q_full, "q_full", self.num_full());
            return Eigen::VectorXd(self.independent_from_full(arg.vector()));
          },
          py::arg("q_full"), "q from q_full (the leaders' values).")
      .def_property_readonly(
          "canonical_point_cloud",
          [](const HandModel& self) { return Points3(self.point_cloud().p_L); },
          "The robot cloud's points in their links' frames (N x 3).")
      .def_property_readonly(
          "point_cloud_links",
          [](const HandModel& self) {
            const std::vector<int>& links = self.point_cloud().link;
            return py::array_t<int>(static_cast<py::ssize_t>(links.size()), links.data());
          },
          "Link index of each cloud point (N,).")
      .def(
          "fk",
          [](const HandModel& self, py::object q) {
            const Eigen::VectorXd q_full = full_configuration(self, q, "q");
            HandData data(self);
            forward_kinematics(self, data, q_full);
            return poses_array(data);
          },
          py::arg("q"),
          "World pose of every link: (num_links, 4, 4) homogeneous matrices X_WL. q: q_full (num_full,) or "
          "independent q (num_independent,).")
      .def(
          "fk_batch",
          [](const HandModel& self, py::object q) {
            const Eigen::MatrixXd Q = full_configurations(self, q, "q");
            std::vector<HandData> data;
            {
              py::gil_scoped_release release;
              data = forward_kinematics_batch(self, Q);
            }
            const py::ssize_t n = static_cast<py::ssize_t>(data.size()), links = self.num_links();
            py::array_t<double> out({n, links, py::ssize_t(4), py::ssize_t(4)});
            auto view = out.mutable_unchecked<4>();
            for (py::ssize_t i = 0; i < n; ++i)
              for (py::ssize_t l = 0; l < links; ++l) {
                const Eigen::Matrix4d X = data[i].X_WL[l].matrix();
                for (int r = 0; r < 4; ++r)
                  for (int c = 0; c < 4; ++c) view(i, l, r, c) = X(r, c);
              }
            return out;
          },
          py::arg("q"), "Batched fk over an (n, num_full) array: (n, num_links, 4, 4), in parallel.")
      .def(
          "jacobian",
          [](const HandModel& self, py::object q, py::object link, py::object p_L, const std::string& columns) {
            const Eigen::VectorXd q_full = full_configuration(self, q, "q");
            const int index = link_index(self, link);
            const VectorArg point = vector_arg(p_L, "p_L", 3);
            HandData data(self);
            forward_kinematics(self, data, q_full);
            Eigen::Matrix3Xd J;
            point_jacobian(self, data, index, point.vector(), J, parse_columns(columns));
            return Eigen::MatrixXd(J);
          },
          py::arg("q"), py::arg("link"), py::arg("p_L") = Eigen::Vector3d::Zero().eval(),
          py::arg("columns") = "independent",
          "Translational Jacobian dp_W/dq (3 x num_independent, or 3 x num_full with columns='full') of the "
          "point p_L fixed on `link` (name or index).")
      .def(
          "rotational_jacobian",
          [](const HandModel& self, py::object q, py::object link, const std::string& columns) {
            const Eigen::VectorXd q_full = full_configuration(self, q, "q");
            const int index = link_index(self, link);
            HandData data(self);
            forward_kinematics(self, data, q_full);
            Eigen::Matrix3Xd J;
            rotational_jacobian(self, data, index, J, parse_columns(columns));
            return Eigen::MatrixXd(J);
          },
          py::arg("q"), py::arg("link"), py::arg("columns") = "independent",
          "Rotational Jacobian of `link` (3 x columns).")
      .def(
          "jacobian_batch",
          [](const HandModel& self, py::object q, py::object link, py::object p_L, const std::string& columns) {
            const Eigen::MatrixXd Q = full_configurations(self, q, "q");
            const int index = link_index(self, link);
            const VectorArg point = vector_arg(p_L, "p_L", 3);
            const Eigen::Vector3d p = point.vector();
            const Coordinates which = parse_columns(columns);
            const py::ssize_t n = Q.rows(),
                              cols = which == Coordinates::kFull ? self.num_full() : self.num_independent();
            py::array_t<double> out({n, py::ssize_t(3), cols});
            double* target = out.mutable_data();
            {
              py::gil_scoped_release release;
              const std::vector<HandData> data = forward_kinematics_batch(self, Q);
              Eigen::Matrix3Xd J;
              for (py::ssize_t i = 0; i < n; ++i) {
                point_jacobian(self, data[i], index, p, J, which);
                Eigen::Map<RowMatrixXd>(target + i * 3 * cols, 3, cols) = J;
              }
            }
            return out;
          },
          py::arg("q"), py::arg("link"), py::arg("p_L") = Eigen::Vector3d::Zero().eval(),
          py::arg("columns") = "independent", "Batched jacobian: (n, 3, columns).")
      .def(
          "point_cloud",
          [](const HandModel& self, py::object q) {
            const Eigen::VectorXd q_full = full_configuration(self, q, "q");
            HandData data(self);
            forward_kinematics(self, data, q_full);
            return posed_point_cloud(self, data);
          },
          py::arg("q"), "The robot point cloud posed at q: (N, 3) in world (N = 512 by default).")
      .def(
          "point_cloud_batch",
          [](const HandModel& self, py::object q) {
            const Eigen::MatrixXd Q = full_configurations(self, q, "q");
            Points3 cloud;
            {
              py::gil_scoped_release release;
              cloud = posed_point_cloud_batch(self, Q);
            }
            const py::ssize_t n = Q.rows(), N = self.point_cloud().size();
            // Row-major N*n x 3 is already (n, N, 3) in memory: hand the buffer over without a copy.
            auto* owned = new Points3(std::move(cloud));
            py::capsule free_when_done(owned, [](void* p) { delete static_cast<Points3*>(p); });
            return py::array_t<double>({n, N, py::ssize_t(3)}, owned->data(), free_when_done);
          },
          py::arg("q"), "Batched point_cloud over an (n, num_full) array: (n, N, 3).")
      .def("__repr__", [](const HandModel& self) {
        return "<dexsynth.Hand '" + self.name() + "': " + std::to_string(self.num_full()) + " full, " +
               std::to_string(self.num_independent()) + " independent coordinates, " +
               std::to_string(self.num_links()) + " links>";
      });
}

}  // namespace dexsynth::python
