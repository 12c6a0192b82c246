#!/bin/bash
# Writes the bad inputs of bad_inputs.tsv into folder W (and a few good ones they are made from).
# Usage: make_bad_inputs.sh DEXSYNTH DEMO_HAND_URDF W. Every file is made here, at run time; the good
# grasp, results and matrix files come from the program itself (fixed seeds).
set -euo pipefail
BIN=$1 DEMO=$2 W=$3
mkdir -p "$W"
cd "$W"

# --- URDFs -----------------------------------------------------------------------------------------
: > empty.urdf
printf '<robot name="t"><link name="a"><visual>' > truncated.urdf
printf '<?xml version="1.0"?>\n<hand name="t"/>\n' > norobot.urdf
# urdf LINKS... JOINTS...: a robot named t; each link a box 1 cm, each joint "name:type:parent:child[:extra]".
link() { echo "  <link name=\"$1\"><collision><geometry>${2:-<box size=\"0.01 0.01 0.01\"/>}</geometry></collision></link>"; }
joint() {
  echo "  <joint name=\"$1\" type=\"$2\"><parent link=\"$3\"/><child link=\"$4\"/><axis xyz=\"${6:-0 0 1}\"/>$5</joint>"
}
LIM='<limit lower="0" upper="1" effort="1" velocity="1"/>'
robot() { echo '<?xml version="1.0"?>'; echo '<robot name="t">'; cat; echo '</robot>'; }
{ link a; link b; link c; joint j1 revolute a b "$LIM"; joint j2 revolute b c "$LIM"; joint j3 revolute c b "$LIM"; } | robot > cycle.urdf
{ link a; link b; link c; joint j1 revolute a c "$LIM"; joint j2 revolute b c "$LIM"; } | robot > two_parents.urdf
{ link a; link b; joint j3 revolute a b '<limit lower="2" upper="1" effort="1" velocity="1"/>'; } | robot > limits_inverted.urdf
{ link a; link b; joint j1 revolute a b '<limit lower="nan" upper="1" effort="1" velocity="1"/>'; } | robot > limit_nan.urdf
{ link a; link b; joint j1 revolute a b "$LIM" "0 0 0"; } | robot > zero_axis.urdf
{ link a; link b; joint j1 revolute a b ''; } | robot > no_limit.urdf
{ link a; link b; joint j1 revolute a ghost "$LIM"; } | robot > undefined_link.urdf
{ link a; link b; joint j1 floating a b ''; } | robot > floating.urdf
# urdfdom reads "0.01junk" as 0.01 (fuzz_urdf): refused naming the line, the attribute and the token.
{ link a; link b; joint j1 revolute a b "$LIM<origin xyz=\"0 0.01junk 0\"/>"; } | robot > number_with_junk.urdf
{ link a; link b; link c; joint j1 revolute a b "$LIM"; joint j1 revolute b c "$LIM"; } | robot > duplicate_joint.urdf
{ link a; link b; link c; joint j1 revolute a b "$LIM<mimic joint=\"j2\"/>"; joint j2 revolute b c "$LIM<mimic joint=\"j1\"/>"; } | robot > mimic_cycle.urdf
{ link a; link b; joint j1 revolute a b "$LIM<mimic joint=\"nope\"/>"; } | robot > mimic_unknown.urdf
{ link a '<mesh filename="missing_mesh.stl"/>'; link b; joint j1 revolute a b "$LIM"; } | robot > missing_mesh.urdf
{ link a '<box size="0.01 -0.01 0.01"/>'; link b; joint j1 revolute a b "$LIM"; } | robot > negative_box.urdf
{ link a '<mesh filename="package://nopackage"/>'; link b; joint j1 revolute a b "$LIM"; } | robot > bad_package.urdf
{ echo '  <link name="a"/>'; echo '  <link name="b"/>'; joint j1 revolute a b "$LIM"; } | robot > no_geometry.urdf
{ link a '<mesh filename="nan_vertex.obj"/>'; link b; joint j1 revolute a b "$LIM"; } | robot > nan_mesh_link.urdf
sed 's/name="index_pip" type="revolute"/name="index_pip" type="revolute_typo"/' "$DEMO" > unknown_joint_type.urdf
sed 's/xyz="0 0 0.045" rpy="0 0 0"/xyz="0 0 inf" rpy="0 0 0"/' "$DEMO" > origin_inf.urdf

# --- meshes ----------------------------------------------------------------------------------------
: > empty.stl
cube_obj() {  # a unit-centimetre cube, then whatever the caller appends
  printf 'v 0 0 0\nv 0.01 0 0\nv 0.01 0.01 0\nv 0 0.01 0\nv 0 0 0.01\nv 0.01 0 0.01\nv 0.01 0.01 0.01\nv 0 0.01 0.01\n'
  printf 'f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n'
}
cube_obj > cube.obj
{ cube_obj; printf 'v nan 0 0\nf 1 2 9\n'; } > nan_vertex.obj
{ cube_obj | sed 's/^v 0.01 0.01 0.01$/v 0.01 0.01 1e30/'; } > huge_vertex.obj
{ cube_obj | sed 's/^v 0.01 0.01 0.01$/v 0.01 0.01 1e300/'; } > overflow_vertex.obj
{ cube_obj; printf 'f 1 2 99\n'; } > bad_index.obj
{ cube_obj; printf 'f 1 2 x\n'; } > bad_corner.obj
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 3 2 1\n' > degenerate.obj
printf 'v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0.05 0.05 0\nf 1 2 3\nf 2 4 3\nf 3 2 1\nf 3 4 2\n' > flat.obj
printf 'v 0 0 0\nv 1 0 0\n' > no_faces.obj
printf 'solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex inf 0 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid t\n' > inf_vertex.stl
# A binary STL whose header claims 2^31 triangles but holds one.
{ head -c 80 /dev/zero; printf '\xff\xff\xff\x7f'; head -c 50 /dev/zero; } > truncated_binary.stl
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n' > truncated.ply
printf 'this is not a mesh at all\n' > garbage.stl
# A header that never ends (assimp looped for ever on it).
printf 'ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelementend_header\n0 0 0\n' > no_end_header.ply
# A face promised, none given (and a control byte in the vertices): assimp's triangulation aborted on it.
printf 'ply\nformat ascii 0.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\x141 0 0\n' > face_without_vertices.ply
cp cube.obj cube.xyz

# --- grasp, results and matrix files ---------------------------------------------------------------
"$BIN" generate --hand "$DEMO" --object sphere:0.03 -n 3 --seed 1 --explore-steps 20 --quiet --out good.h5 > /dev/null
"$BIN" dro matrix --hand "$DEMO" --object sphere:0.03 --in good.h5 --out matrices.npy > /dev/null
"$BIN" dro matrix --hand "$DEMO" --object sphere:0.03 --in good.h5 --out matrices.h5 > /dev/null
: > empty.h5
head -c 1500 good.h5 > truncated.h5
printf 'not an hdf5 file\n' > text.h5
/usr/bin/python3 - <<'PY'
import shutil, h5py, numpy as np
good = h5py.File("good.h5", "r")
q, names = good["q"][()], good.attrs["joint_names"]
def grasp_file(path, q, names=names, **extra):
    with h5py.File(path, "w") as f:
        if q is not None: f["q"] = q
        if names is not None: f.attrs["joint_names"] = names
        for k, v in extra.items(): f[k] = v
grasp_file("no_q.h5", None, x=np.zeros(3))
grasp_file("no_names.h5", q, None)
grasp_file("q_strings.h5", np.array([b"a", b"b"]))
grasp_file("q_int.h5", q.astype(np.int32))
grasp_file("q_1d.h5", q[0])
grasp_file("q_3d.h5", q[None])
grasp_file("q_cols.h5", q[:, :-1])
grasp_file("q_nan.h5", np.where(np.arange(q.size).reshape(q.shape) == 7, np.nan, q))
grasp_file("q_inf.h5", np.where(np.arange(q.size).reshape(q.shape) == 7, np.inf, q))
grasp_file("wrong_names.h5", q, [n + "_x" for n in names])
grasp_file("names_int.h5", q, np.arange(q.shape[1]))
# Closing poses: a pre-grasp without its squeeze; a squeeze whose base pose is not the grasp's.
grasp_file("pregrasp_alone.h5", q, q_pregrasp=q)
moved = q.copy()
moved[1, 0] += 0.01
grasp_file("squeeze_moved_base.h5", q, q_pregrasp=q, q_squeeze=moved)
# A q whose header claims 2^40 x 15 values (chunked, so the file stays small) with nothing written.
with h5py.File("q_huge.h5", "w") as f:
    f.create_dataset("q", shape=(2**40, q.shape[1]), dtype="f8", chunks=(1, q.shape[1]))
    f.attrs["joint_names"] = names
# .npy matrices: the header written by hand so that any field can be wrong.
m = np.load("matrices.npy")
def npy(path, descr, shape, data, fortran=False, magic=b"\x93NUMPY\x01\x00"):
    header = "{'descr': '%s', 'fortran_order': %s, 'shape': %s, }" % (descr, fortran, shape)
    header = header.encode() + b" " * (63 - (len(header) + 10) % 64) + b"\n"
    with open(path, "wb") as f:
        f.write(magic + len(header).to_bytes(2, "little") + header + data)
for name in ("int32", "bigendian", "shape_text", "shape_negative", "shape_huge", "truncated", "rank4", "badmagic", "nan", "2d"):
    shutil.copy("matrices.object_points.npy", name + ".object_points.npy")
npy("int32.npy", "<i4", m.shape, m.astype("<i4").tobytes())
npy("bigendian.npy", ">f8", m.shape, m.astype(">f8").tobytes())
npy("shape_text.npy", "<f8", "(abc, 3)", m.tobytes())
npy("shape_negative.npy", "<f8", "(-1, 3)", m.tobytes())
npy("shape_huge.npy", "<f8", "(100000000000, 100000000000, 100000)", m.tobytes())
npy("truncated.npy", "<f8", m.shape, m.tobytes()[:100])
npy("rank4.npy", "<f8", m.shape + (1,), m.tobytes())
npy("badmagic.npy", "<f8", m.shape, m.tobytes(), magic=b"\x93NUMPZ\x01\x00")
mn = m.copy(); mn.flat[5] = np.nan
npy("nan.npy", "<f8", m.shape, mn.tobytes())
npy("2d.npy", "<f8", m.shape[1:], m[0].tobytes())
with h5py.File("matrices.h5", "r") as src, h5py.File("matrices_no_points.h5", "w") as f:
    for k in src:
        if k != "object_points": src.copy(k, f)
    for k, v in src.attrs.items(): f.attrs[k] = v
with h5py.File("matrices.h5", "r") as src, h5py.File("matrices_int.h5", "w") as f:
    for k in src:
        if k == "distances": f[k] = np.array([b"x"])
        else: src.copy(k, f)
    for k, v in src.attrs.items(): f.attrs[k] = v
PY
printf '0 0 0\n1 2\n' > points_short.txt
printf '0 0 nan\n' > points_nan.txt
printf 'builtin:2\n/no/such/object.stl\n' > objects_missing.txt
touch a_file
mkdir -p out
