// dexsynth.Object: an object loaded as synthesis reads it (load_synthesis_target): the ObjectModel, its
// distance field and the surface samples; signed distances, samples, partial views, mass properties.

#include "common.h"
#include "dexsynth/core/parallel.h"
#include "dexsynth/core/random.h"

namespace dexsynth::python {

void register_object(py::module_& m) {
  py::class_<MassProperties>(m, "MassProperties", "Mass properties per unit density.")
      .def_readonly("volume", &MassProperties::volume, "m^3")
      .def_readonly("center_of_mass", &MassProperties::center_of_mass, "p_OCm (m)")
      .def_readonly("unit_inertia", &MassProperties::unit_inertia,
                    "Inertia about the centre of mass per unit density (m^5)")
      .def("mass", &MassProperties::mass, py::arg("density"))
      .def("inertia", &MassProperties::inertia, py::arg("density"));

  py::class_<PyObject, std::shared_ptr<PyObject>> object(
      m, "Object",
      "An object as synthesis reads it: a mesh file (OBJ, STL, PLY) or a procedural spec (sphere:R, "
      "box:X,Y,Z, cylinder:R,L, capsule:R,L, ellipsoid:A,B,C, torus:R,r, superquadric:A,B,C,E1,E2), its "
      "distance field (distance: default|cached|exact|analytic) and 4096 surface samples drawn from `seed` "
      "(what `dexsynth generate --object SOURCE --seed SEED` loads). The object frame is the world frame.");
  object.def(py::init([](const std::string& source, const std::string& distance, std::uint64_t seed,
                         const std::string& grid_file) {
               auto made = std::make_shared<PyObject>();
               made->source = source;
               made->distance = distance;
               made->seed = seed;
               py::gil_scoped_release release;
               made->target = load_synthesis_target(source, distance, seed, std::filesystem::path(grid_file));
               return made;
             }),
             py::arg("source"), py::arg("distance") = "default", py::arg("seed") = 0,
             py::arg("grid_file") = "",
             "Loads the object. Raises ValueError (InputError) naming the file or spec and the rule broken.");
  object.def_property_readonly("source", [](const PyObject& self) { return self.source; })
      .def_property_readonly("seed", [](const PyObject& self) { return self.seed; })
      .def_property_readonly("name", [](const PyObject& self) { return self.target.model->name(); })
      .def_property_readonly(
          "distance_mode",
          [](const PyObject& self) { return std::string(to_string(self.target.field->mode())); })
      .def_property_readonly("min_corner",
                             [](const PyObject& self) { return self.target.model->min_corner(); })
      .def_property_readonly("max_corner",
                             [](const PyObject& self) { return self.target.model->max_corner(); })
      .def_property_readonly(
          "sign_rule",
          [](const PyObject& self) { return std::string(to_string(self.target.model->sign_rule())); })
      .def_property_readonly(
          "num_convex_pieces",
          [](const PyObject& self) { return self.target.model->convex_pieces().pieces.size(); })
      .def_property_readonly(
          "vertices", [](const PyObject& self) { return self.target.model->mesh().vertices; },
          "The cleaned mesh's vertices (V x 3).")
      .def_property_readonly(
          "faces", [](const PyObject& self) { return self.target.model->mesh().faces; },
          "The cleaned mesh's triangles (F x 3 vertex indices, wound outwards).")
      .def_property_readonly(
          "surface_points", [](const PyObject& self) { return self.target.surface.points; },
          "The surface samples synthesis uses (4096 x 3).")
      .def_property_readonly(
          "surface_normals", [](const PyObject& self) { return self.target.surface.normals; },
          "Their outward normals (4096 x 3).")
      .def(
          "signed_distance",
          [](const PyObject& self, py::object points, bool exact) {
            const MatrixArg arg = matrix_arg(points, "points", -1, 3, true);
            const Points3 p = arg.matrix();
            Eigen::VectorXd distance(p.rows());
            Points3 normal(p.rows(), 3);
            {
              py::gil_scoped_release release;
              if (exact) {
                self.target.model->signed_distances(p, distance, &normal);
              } else {
                const ObjectField& field = *self.target.field;
                parallel_for_each_index(Eigen::Index(0), p.rows(), [&](Eigen::Index i) {
                  Eigen::Vector3d gradient;
                  distance[i] = field.signed_distance(p.row(i).transpose(), &gradient, nullptr);
                  normal.row(i) = gradient.transpose();
                });
              }
            }
            return py::make_tuple(distance, normal);
          },
          py::arg("points"), py::arg("exact") = false,
          "(distances (n,), gradients (n, 3)) at (n, 3) points: negative inside; the gradient is the "
          "outward normal where its norm is 1. exact=False: the field the energies read (distance_mode); "
          "exact=True: the mesh's exact AABB-tree query.")
      .def(
          "sample_surface",
          [](const PyObject& self, int count, std::uint64_t seed) {
            if (count <= 0) throw InputError("count: must be positive (got " + std::to_string(count) + ")");
            Random random(seed);
            const SurfaceSamples samples = self.target.model->sample_surface(count, random);
            return py::make_tuple(samples.points, samples.normals);
          },
          py::arg("count"), py::arg("seed") = 0,
          "(points (count, 3), normals (count, 3)) uniform over the area.")
      .def(
          "partial_view",
          [](const PyObject& self, int count, std::uint64_t seed) {
            if (count <= 0) throw InputError("count: must be positive (got " + std::to_string(count) + ")");
            Random random(seed);
            const SurfaceSamples cloud = self.target.model->sample_surface(2 * count, random);
            Eigen::Vector3d direction;
            const SurfaceSamples view = partial_view(cloud, random, &direction);
            return py::make_tuple(view.points, view.normals, direction);
          },
          py::arg("count"), py::arg("seed") = 0,
          "The seed's partial view: 2 count surface samples, the half facing a random direction kept. "
          "Returns (points (count, 3), normals (count, 3), direction (3,)).")
      .def_property_readonly(
          "mass_properties", [](const PyObject& self) { return self.target.model->mass_properties(); },
          "From the mesh when closed, else from the convex pieces (mass_source).")
      .def_property_readonly(
          "mass_source",
          [](const PyObject& self) { return std::string(to_string(self.target.model->mass_source())); })
      .def_property_readonly(
          "centre_of_mass", [](const PyObject& self) { return self.target.field->centre_of_mass(); },
          "The force-closure torque reference.")
      .def_property_readonly("length_scale",
                             [](const PyObject& self) { return self.target.field->length_scale(); })
      .def("__repr__", [](const PyObject& self) {
        return "<dexsynth.Object '" + self.target.model->name() + "' from '" + self.source + "'>";
      });
}

}  // namespace dexsynth::python
