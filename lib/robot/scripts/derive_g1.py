#!/usr/bin/env python3
"""Writes lib/robot/src/g1_table.cpp, the built-in Unitree G1 29-DoF model, from the official
unitree_ros files (g1_29dof_rev_1_0.xml / .urdf and the STL meshes, BSD-3-Clause).

    python3 lib/robot/scripts/derive_g1.py [--robot-dir ../shared/data/robots/unitree_g1]
                                           [--out lib/robot/src/g1_table.cpp]

What comes from where (robot-side.md sections 2 and 3.2):
  * bodies, offsets, quaternions, joint axes, position ranges, effort limits (actuatorfrcrange),
    masses, centres of mass and inertias (diaginertia rotated by the inertial quat into the body
    frame), sites: the MJCF, transcribed as numbers;
  * velocity limits: the URDF <limit velocity>;
  * armatures: the motor class of each joint (SONIC's table; 2 x 5020 for the dual-motor ankles
    and waist roll / pitch);
  * GMR's welded, massless toe frames left_toe_link / right_toe_link at (0.1, 0, -0.02) in the
    ankle roll links;
  * collision geometry: the MJCF's own primitives (foot contact spheres, shoulder cylinders) plus
    one capsule, box or sphere fitted to the vertices of every mesh on a body (see fit_primitive);
  * the hardware -> IsaacLab joint map from IsaacLab's joint order.
Python 3 standard library only. The meshes are read, never copied.
"""
import argparse
import math
import os
import struct
import sys
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))

# Hardware (DDS motor index) order, robot-side.md 2.1; the MJCF must list its hinges this way.
HARDWARE_ORDER = [
    "left_hip_pitch_joint", "left_hip_roll_joint", "left_hip_yaw_joint", "left_knee_joint",
    "left_ankle_pitch_joint", "left_ankle_roll_joint",
    "right_hip_pitch_joint", "right_hip_roll_joint", "right_hip_yaw_joint", "right_knee_joint",
    "right_ankle_pitch_joint", "right_ankle_roll_joint",
    "waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint",
    "left_shoulder_pitch_joint", "left_shoulder_roll_joint", "left_shoulder_yaw_joint",
    "left_elbow_joint", "left_wrist_roll_joint", "left_wrist_pitch_joint", "left_wrist_yaw_joint",
    "right_shoulder_pitch_joint", "right_shoulder_roll_joint", "right_shoulder_yaw_joint",
    "right_elbow_joint", "right_wrist_roll_joint", "right_wrist_pitch_joint",
    "right_wrist_yaw_joint",
]

# IsaacLab (policy) order, robot-side.md 3.2: left/right/waist interleaved level by level.
ISAACLAB_ORDER = [
    "left_hip_pitch_joint", "right_hip_pitch_joint", "waist_yaw_joint",
    "left_hip_roll_joint", "right_hip_roll_joint", "waist_roll_joint",
    "left_hip_yaw_joint", "right_hip_yaw_joint", "waist_pitch_joint",
    "left_knee_joint", "right_knee_joint",
    "left_shoulder_pitch_joint", "right_shoulder_pitch_joint",
    "left_ankle_pitch_joint", "right_ankle_pitch_joint",
    "left_shoulder_roll_joint", "right_shoulder_roll_joint",
    "left_ankle_roll_joint", "right_ankle_roll_joint",
    "left_shoulder_yaw_joint", "right_shoulder_yaw_joint",
    "left_elbow_joint", "right_elbow_joint",
    "left_wrist_roll_joint", "right_wrist_roll_joint",
    "left_wrist_pitch_joint", "right_wrist_pitch_joint",
    "left_wrist_yaw_joint", "right_wrist_yaw_joint",
]
# SONIC's isaaclab_to_mujoco as quoted in robot-side.md 3.2 (IsaacLab index of hardware joint h);
# the map computed from the two name lists must equal it.
SONIC_ISAACLAB_TO_MUJOCO = [0, 3, 6, 9, 13, 17, 1, 4, 7, 10, 14, 18, 2, 5, 8,
                            11, 15, 19, 21, 23, 25, 27, 12, 16, 20, 22, 24, 26, 28]

# Reflected rotor inertia per motor class [kg m^2] (robot-side.md 3.2).
ARMATURE_5020 = 0.003609725
ARMATURE_7520_14 = 0.010177520
ARMATURE_7520_22 = 0.025101925
ARMATURE_4010 = 0.00425


def armature(joint):
    j = joint.replace("left_", "").replace("right_", "")
    if j in ("hip_pitch_joint", "hip_roll_joint", "knee_joint"):
        return ARMATURE_7520_22
    if j in ("hip_yaw_joint", "waist_yaw_joint"):
        return ARMATURE_7520_14
    if j in ("ankle_pitch_joint", "ankle_roll_joint", "waist_roll_joint", "waist_pitch_joint"):
        return 2.0 * ARMATURE_5020  # two 5020 motors through a linkage
    if j in ("shoulder_pitch_joint", "shoulder_roll_joint", "shoulder_yaw_joint", "elbow_joint",
             "wrist_roll_joint"):
        return ARMATURE_5020
    if j in ("wrist_pitch_joint", "wrist_yaw_joint"):
        return ARMATURE_4010
    raise SystemExit("no motor class for " + joint)


TOE_OFFSET = (0.1, 0.0, -0.02)  # GMR's toe frames in the ankle roll links
SKIP_MESHES = {"logo_link"}      # a thin decal on the chest, inside the torso's box
# Flat or blocky parts whose box is a far better fit than a capsule (the soles stay flat).
BOX_MESHES = {"pelvis", "pelvis_contour_link", "torso_link", "left_ankle_roll_link",
              "right_ankle_roll_link"}

# ---------------------------------------------------------------- small linear algebra


def floats(text, n=None):
    v = [float(x) for x in text.split()]
    if n is not None and len(v) != n:
        raise SystemExit("expected %d numbers, got %r" % (n, text))
    return v


def qnorm(q):
    s = math.sqrt(sum(x * x for x in q))
    return [x / s for x in q]


def qmat(q):
    w, x, y, z = qnorm(q)
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def mat_quat(R):
    """Rotation matrix -> unit quaternion (w >= 0)."""
    t = R[0][0] + R[1][1] + R[2][2]
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = [0.25 * s, (R[2][1] - R[1][2]) / s, (R[0][2] - R[2][0]) / s, (R[1][0] - R[0][1]) / s]
    elif R[0][0] > R[1][1] and R[0][0] > R[2][2]:
        s = math.sqrt(1.0 + R[0][0] - R[1][1] - R[2][2]) * 2
        q = [(R[2][1] - R[1][2]) / s, 0.25 * s, (R[0][1] + R[1][0]) / s, (R[0][2] + R[2][0]) / s]
    elif R[1][1] > R[2][2]:
        s = math.sqrt(1.0 + R[1][1] - R[0][0] - R[2][2]) * 2
        q = [(R[0][2] - R[2][0]) / s, (R[0][1] + R[1][0]) / s, 0.25 * s, (R[1][2] + R[2][1]) / s]
    else:
        s = math.sqrt(1.0 + R[2][2] - R[0][0] - R[1][1]) * 2
        q = [(R[1][0] - R[0][1]) / s, (R[0][2] + R[2][0]) / s, (R[1][2] + R[2][1]) / s, 0.25 * s]
    if q[0] < 0:
        q = [-x for x in q]
    return qnorm(q)


def matvec(R, v):
    return [sum(R[i][k] * v[k] for k in range(3)) for i in range(3)]


def jacobi_eigen(A):
    """Eigenvalues and eigenvectors (columns of V) of a symmetric 3x3 matrix."""
    a = [row[:] for row in A]
    V = [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)]
    for _ in range(100):
        off = max(abs(a[0][1]), abs(a[0][2]), abs(a[1][2]))
        if off < 1e-15:
            break
        for p, q in ((0, 1), (0, 2), (1, 2)):
            if abs(a[p][q]) < 1e-300:
                continue
            theta = (a[q][q] - a[p][p]) / (2 * a[p][q])
            t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1))
            c = 1 / math.sqrt(t * t + 1)
            s = t * c
            for k in range(3):  # A <- A J
                akp, akq = a[k][p], a[k][q]
                a[k][p], a[k][q] = c * akp - s * akq, s * akp + c * akq
            for k in range(3):  # A <- J^T A
                apk, aqk = a[p][k], a[q][k]
                a[p][k], a[q][k] = c * apk - s * aqk, s * apk + c * aqk
            for k in range(3):
                vkp, vkq = V[k][p], V[k][q]
                V[k][p], V[k][q] = c * vkp - s * vkq, s * vkp + c * vkq
    return [a[i][i] for i in range(3)], V


# ---------------------------------------------------------------- meshes and the fits


def read_stl(path):
    with open(path, "rb") as f:
        data = f.read()
    if len(data) >= 84:
        n = struct.unpack_from("<I", data, 80)[0]
        if 84 + 50 * n == len(data):
            verts = []
            for i in range(n):
                v = struct.unpack_from("<9f", data, 84 + 50 * i + 12)
                verts.extend((v[0:3], v[3:6], v[6:9]))
            return verts
    verts = []  # ASCII STL
    for line in data.decode("ascii", "replace").splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[0] == "vertex":
            verts.append(tuple(float(x) for x in parts[1:]))
    if not verts:
        raise SystemExit(path + ": not an STL file")
    return verts


def fit_primitive(verts, force_box=False):
    """A capsule, box or sphere around the vertices, in the mesh frame.

    The axes are the principal axes of the vertex cloud; the extents are the vertex bounds
    along them (an oriented bounding box). Long shapes (longest extent 1.4x the next) become
    capsules along the longest axis with the radius of the larger cross-section half extent;
    near-cubic ones (extents within 1.25x) spheres of the mean half extent; the rest boxes.
    force_box: the body-frame axis-aligned bounding box instead.
    """
    n = len(verts)
    mean = [sum(v[i] for v in verts) / n for i in range(3)]
    C = [[0.0] * 3 for _ in range(3)]
    for v in verts:
        d = [v[i] - mean[i] for i in range(3)]
        for i in range(3):
            for j in range(3):
                C[i][j] += d[i] * d[j]
    _, V = jacobi_eigen(C)
    axes = [[V[r][c] for r in range(3)] for c in range(3)]
    lo = [math.inf] * 3
    hi = [-math.inf] * 3
    for v in verts:
        for k in range(3):
            p = sum(axes[k][i] * v[i] for i in range(3))
            lo[k] = min(lo[k], p)
            hi[k] = max(hi[k], p)
    half = [(hi[k] - lo[k]) / 2 for k in range(3)]
    mid = [(hi[k] + lo[k]) / 2 for k in range(3)]
    centre = [sum(axes[k][i] * mid[k] for k in range(3)) for i in range(3)]
    order = sorted(range(3), key=lambda k: -half[k])  # longest first
    a, b, c = order
    # Frame: z along the longest axis (capsule convention), x along the second.
    ex, ez = axes[b], axes[a]
    ey = [ez[1] * ex[2] - ez[2] * ex[1], ez[2] * ex[0] - ez[0] * ex[2], ez[0] * ex[1] - ez[1] * ex[0]]
    R = [[ex[i], ey[i], ez[i]] for i in range(3)]
    quat = mat_quat(R)
    if force_box:  # axis-aligned in the body frame: these parts (soles, trunk) are built so
        lo = [min(v[i] for v in verts) for i in range(3)]
        hi = [max(v[i] for v in verts) for i in range(3)]
        return ("kBox", [(hi[i] + lo[i]) / 2 for i in range(3)], [1.0, 0.0, 0.0, 0.0],
                [(hi[i] - lo[i]) / 2 for i in range(3)])
    if half[a] > 1.4 * half[b]:
        radius = half[b]
        return "kCapsule", centre, quat, [radius, max(half[a] - radius, 0.0), 0.0]
    if half[a] < 1.25 * half[c]:
        r = (half[a] + half[b] + half[c]) / 3
        return "kSphere", centre, [1.0, 0.0, 0.0, 0.0], [r, 0.0, 0.0]
    return "kBox", centre, quat, [half[b], half[c], half[a]]


# ---------------------------------------------------------------- reading the official files


def compose(pos_a, quat_a, pos_b, quat_b):
    """Pose b given in frame a -> pose in a's parent."""
    Ra = qmat(quat_a)
    p = [pos_a[i] + matvec(Ra, pos_b)[i] for i in range(3)]
    w1, x1, y1, z1 = qnorm(quat_a)
    w2, x2, y2, z2 = qnorm(quat_b)
    q = [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
         w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]
    return p, qnorm(q)


def read_mjcf(path, robot_dir):
    root = ET.parse(path).getroot()
    compiler = root.find("compiler")
    if compiler is not None and compiler.get("angle", "degree") != "radian":
        raise SystemExit(path + ": expected compiler angle=\"radian\"")
    meshdir = compiler.get("meshdir", "") if compiler is not None else ""
    mesh_files = {}
    for asset in root.findall("asset"):
        for m in asset.findall("mesh"):
            mesh_files[m.get("name")] = m.get("file")
    bodies, joints, geoms, visuals, sites = [], [], [], [], []

    def walk(el, parent):
        bi = len(bodies)
        name = el.get("name")
        pos = floats(el.get("pos", "0 0 0"), 3)
        quat = qnorm(floats(el.get("quat", "1 0 0 0"), 4))
        inert = el.find("inertial")
        mass, com, inertia = 0.0, [0.0] * 3, [0.0] * 6
        if inert is not None:
            mass = float(inert.get("mass"))
            com = floats(inert.get("pos", "0 0 0"), 3)
            R = qmat(floats(inert.get("quat", "1 0 0 0"), 4))
            d = floats(inert.get("diaginertia"), 3)
            I = [[sum(R[i][k] * d[k] * R[j][k] for k in range(3)) for j in range(3)]
                 for i in range(3)]
            inertia = [I[0][0], I[1][1], I[2][2], I[0][1], I[0][2], I[1][2]]
        bodies.append(dict(name=name, parent=parent, pos=pos, quat=quat, mass=mass, com=com,
                           inertia=inertia))
        for j in el.findall("joint"):
            if j.get("type", "hinge") == "free":
                continue
            if j.get("type", "hinge") != "hinge":
                raise SystemExit(path + ": joint " + j.get("name") + " is not a hinge")
            if floats(j.get("pos", "0 0 0"), 3) != [0.0, 0.0, 0.0]:
                raise SystemExit(path + ": joint " + j.get("name") + " is off the body origin")
            lo, hi = floats(j.get("range"), 2)
            frc = floats(j.get("actuatorfrcrange"), 2)
            ax = floats(j.get("axis", "0 0 1"), 3)
            n = math.sqrt(sum(x * x for x in ax))
            joints.append(dict(name=j.get("name"), body=bi, axis=[x / n for x in ax], lower=lo,
                               upper=hi, effort=max(abs(frc[0]), abs(frc[1]))))
        seen_meshes = set()
        for g in el.findall("geom"):
            gpos = floats(g.get("pos", "0 0 0"), 3)
            gquat = qnorm(floats(g.get("quat", "1 0 0 0"), 4))
            gtype = g.get("type", "sphere")
            if gtype == "mesh":
                mesh = g.get("mesh")
                key = (mesh, tuple(gpos), tuple(gquat))
                if key in seen_meshes:
                    continue  # the same mesh as visual (group 1) and as collider
                seen_meshes.add(key)
                file = mesh_files[mesh]
                visuals.append(dict(body=bi, mesh=mesh, file=file, pos=gpos, quat=gquat))
                if mesh in SKIP_MESHES:
                    continue
                verts = read_stl(os.path.join(robot_dir, meshdir, file))
                t, c, q, size = fit_primitive(verts, mesh in BOX_MESHES)
                c, q = compose(gpos, gquat, c, q)
                geoms.append(dict(body=bi, type=t, pos=c, quat=q, size=size))
            elif gtype in ("sphere", "capsule", "cylinder", "box"):
                size = floats(g.get("size"))
                size = (size + [0.0, 0.0])[:3]
                geoms.append(dict(body=bi, type="k" + gtype.capitalize(), pos=gpos, quat=gquat,
                                  size=size))
            else:
                raise SystemExit(path + ": geom type " + gtype + " not handled")
        for s in el.findall("site"):
            sites.append(dict(name=s.get("name"), body=bi, pos=floats(s.get("pos", "0 0 0"), 3),
                              quat=qnorm(floats(s.get("quat", "1 0 0 0"), 4))))
        for child in el.findall("body"):
            walk(child, bi)

    world = root.find("worldbody")
    roots = world.findall("body")
    if len(roots) != 1:
        raise SystemExit(path + ": expected one root body")
    walk(roots[0], -1)
    return bodies, joints, geoms, visuals, sites


def read_urdf_velocities(path):
    root = ET.parse(path).getroot()
    vel = {}
    for j in root.findall("joint"):
        lim = j.find("limit")
        if j.get("type") in ("revolute", "continuous") and lim is not None:
            vel[j.get("name")] = float(lim.get("velocity"))
    return vel


# ---------------------------------------------------------------- writing the table


def num(x):
    if x == 0:
        return "0"
    s = repr(float(x))
    return s


def arr(v):
    return "{" + ", ".join(num(x) for x in v) + "}"


def iarr(v):
    return "{" + ", ".join(str(int(x)) for x in v) + "}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot-dir", default=os.path.join(ROOT, "..", "shared", "data", "robots",
                                                        "unitree_g1"))
    ap.add_argument("--out", default=os.path.join(ROOT, "lib", "robot", "src", "g1_table.cpp"))
    args = ap.parse_args()
    xml = os.path.join(args.robot_dir, "g1_29dof_rev_1_0.xml")
    urdf = os.path.join(args.robot_dir, "g1_29dof_rev_1_0.urdf")
    bodies, joints, geoms, visuals, sites = read_mjcf(xml, args.robot_dir)
    vel = read_urdf_velocities(urdf)

    names = [j["name"] for j in joints]
    if names != HARDWARE_ORDER:
        raise SystemExit(xml + ": hinges are not in hardware order: %r" % names)
    h2i = [ISAACLAB_ORDER.index(n) for n in HARDWARE_ORDER]
    if h2i != SONIC_ISAACLAB_TO_MUJOCO or sorted(h2i) != list(range(29)):
        raise SystemExit("IsaacLab order disagrees with SONIC's isaaclab_to_mujoco table")
    i2h = [HARDWARE_ORDER.index(n) for n in ISAACLAB_ORDER]
    for j in joints:
        j["velocity"] = vel[j["name"]]
        j["armature"] = armature(j["name"])

    base_pos0 = bodies[0]["pos"]
    base_quat0 = bodies[0]["quat"]
    for side in ("left", "right"):
        parent = [b["name"] for b in bodies].index(side + "_ankle_roll_link")
        bodies.append(dict(name=side + "_toe_link", parent=parent, pos=list(TOE_OFFSET),
                           quat=[1.0, 0.0, 0.0, 0.0], mass=0.0, com=[0.0] * 3, inertia=[0.0] * 6))

    out = []
    w = out.append
    w("// GENERATED by lib/robot/scripts/derive_g1.py from unitreerobotics/unitree_ros")
    w("// robots/g1_description/g1_29dof_rev_1_0.{xml,urdf} and its meshes (BSD-3-Clause,")
    w("// Copyright Unitree Robotics). Numbers only; do not edit by hand, rerun the script.")
    w('#include "g1_table.h"')
    w('#include "sh/robot/g1.h"')
    w("")
    w("namespace sh::robot::g1_table {")
    w("")
    w("const double kBasePos0[3] = %s;" % arr(base_pos0))
    w("const double kBaseQuat0[4] = %s;" % arr(base_quat0))
    w("")
    w("// name, parent, pos, quat (w x y z), mass, com, inertia about the com (xx yy zz xy xz yz)")
    w("// in body axes. The root's pos / quat are zero / identity: its pose is the base pose.")
    w("const BodyRow kBodies[] = {")
    for i, b in enumerate(bodies):
        pos, quat = (b["pos"], b["quat"]) if i else ([0.0] * 3, [1.0, 0.0, 0.0, 0.0])
        w('    {"%s", %d, %s, %s, %s, %s, %s},' % (b["name"], b["parent"], arr(pos), arr(quat),
                                                num(b["mass"]), arr(b["com"]), arr(b["inertia"])))
    w("};")
    w("const int kNumBodies = %d;" % len(bodies))
    w("")
    w("// name, body, axis, lower, upper [rad], velocity [rad/s], effort [N m], armature [kg m^2]")
    w("const JointRow kJoints[] = {")
    for j in joints:
        w('    {"%s", %d, %s, %s, %s, %s, %s, %s},' % (
            j["name"], j["body"], arr(j["axis"]), num(j["lower"]), num(j["upper"]),
            num(j["velocity"]), num(j["effort"]), num(j["armature"])))
    w("};")
    w("const int kNumJoints = %d;" % len(joints))
    w("")
    w("// body, type, pos, quat, size (sphere: r; capsule / cylinder: r, half length; box: half")
    w("// extents). Capsules, boxes and spheres fitted to the meshes' vertices; the rest are the")
    w("// MJCF's own primitives.")
    w("const GeomRow kGeoms[] = {")
    for g in geoms:
        w("    {%d, GeomType::%s, %s, %s, %s}," % (g["body"], g["type"], arr(g["pos"]),
                                                 arr(g["quat"]), arr(g["size"])))
    w("};")
    w("const int kNumGeoms = %d;" % len(geoms))
    w("")
    w("// body, mesh name, mesh file, pos, quat")
    w("const VisualRow kVisuals[] = {")
    for v in visuals:
        w('    {%d, "%s", "%s", %s, %s},' % (v["body"], v["mesh"], v["file"], arr(v["pos"]),
                                             arr(v["quat"])))
    w("};")
    w("const int kNumVisuals = %d;" % len(visuals))
    w("")
    w("const SiteRow kSites[] = {")
    for s in sites:
        w('    {"%s", %d, %s, %s},' % (s["name"], s["body"], arr(s["pos"]), arr(s["quat"])))
    w("};")
    w("const int kNumSites = %d;" % len(sites))
    w("")
    w("}  // namespace sh::robot::g1_table")
    w("")
    w("namespace sh::robot {")
    w("")
    w("// Aggregates of constants: initialised before any dynamic initialisation, so other")
    w("// translation units may use them from their own static initialisers.")
    w("const std::array<const char*, kG1NumJoints> kG1JointNames = {")
    for n in HARDWARE_ORDER:
        w('    "%s",' % n)
    w("};")
    w("const std::array<int, kG1NumJoints> kG1HardwareToIsaacLab = {%s};" % iarr(h2i)[1:-1])
    w("const std::array<int, kG1NumJoints> kG1IsaacLabToHardware = {%s};" % iarr(i2h)[1:-1])
    w("")
    w("}  // namespace sh::robot")
    text = "\n".join(out) + "\n"
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, args.out)
    print("wrote %s: %d bodies, %d joints, %d geoms, %d visuals, %d sites" % (
        args.out, len(bodies), len(joints), len(geoms), len(visuals), len(sites)))


if __name__ == "__main__":
    main()
