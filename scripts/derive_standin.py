#!/usr/bin/env python3
"""Derive the built-in stand-in skeleton (55 SMPL-X joints) from the CC0 MakeHuman rigs.

Reads rig.game_engine.json (53 bones) and rig.default.json (jaw, eye.L, eye.R) and prints the
C++ table committed in lib/body/src/standin_skeleton.cpp. Python 3 standard library only.

    python3 scripts/derive_standin.py [RIG_FOLDER] > lib/body/src/standin_skeleton.cpp

RIG_FOLDER defaults to ../shared/data/skeleton-cc0/rigs/standard beside the project.

What it does (facts from shared/reference/body-data-mocap.md 1.8):
  * joint positions are bone heads, converted from Blender/MakeHuman (z up, body facing -y) to
    SMPL-X model space (y up, facing +z): (x, y, z)_smplx = (x, z, -y)_mh;
  * spine3 is the TAIL of spine_03 (its head would make neck/collar offsets ~15 cm too long);
  * the MakeHuman arms hang in an A-pose: each arm is turned into the SMPL-X T-pose by two
    shortest-arc rotations, first about the shoulder so that shoulder->elbow points along +-x
    (applied to the whole arm and hand), then about the elbow so that elbow->wrist points along
    +-x (applied to forearm and hand). The fingers keep their shape relative to the hand.
  * the table keeps MakeHuman's origin (the pelvis lands at y = +0.056, the ball joints at
    y = -0.81); lib/body/src/standin.cpp then moves the built model straight down so its soles
    are 1.30 m below the origin, BEAT2's standing root height (nothing from SMPL-X).
Besides the joints it prints a few "tip" points the procedural mesh needs (top of the head,
chin, toe tips, finger tips), taken from the tails of the corresponding bones.
"""

import json
import math
import os
import sys

# SMPL-X joint order (pose order) -> (rig, bone, head or tail).
JOINTS = [
    ("pelvis", "ge", "pelvis", "head"),
    ("left_hip", "ge", "thigh_l", "head"),
    ("right_hip", "ge", "thigh_r", "head"),
    ("spine1", "ge", "spine_01", "head"),
    ("left_knee", "ge", "calf_l", "head"),
    ("right_knee", "ge", "calf_r", "head"),
    ("spine2", "ge", "spine_03", "head"),
    ("left_ankle", "ge", "foot_l", "head"),
    ("right_ankle", "ge", "foot_r", "head"),
    ("spine3", "ge", "spine_03", "tail"),
    ("left_foot", "ge", "ball_l", "head"),
    ("right_foot", "ge", "ball_r", "head"),
    ("neck", "ge", "neck_01", "head"),
    ("left_collar", "ge", "clavicle_l", "head"),
    ("right_collar", "ge", "clavicle_r", "head"),
    ("head", "ge", "head", "head"),
    ("left_shoulder", "ge", "upperarm_l", "head"),
    ("right_shoulder", "ge", "upperarm_r", "head"),
    ("left_elbow", "ge", "lowerarm_l", "head"),
    ("right_elbow", "ge", "lowerarm_r", "head"),
    ("left_wrist", "ge", "hand_l", "head"),
    ("right_wrist", "ge", "hand_r", "head"),
    ("jaw", "def", "jaw", "head"),
    ("left_eye_smplhf", "def", "eye.L", "head"),
    ("right_eye_smplhf", "def", "eye.R", "head"),
]
FINGERS = ["index", "middle", "pinky", "ring", "thumb"]  # SMPL-X order inside a hand
for side, s in (("left", "l"), ("right", "r")):
    for finger in FINGERS:
        for k in (1, 2, 3):
            JOINTS.append(("%s_%s%d" % (side, finger, k), "ge", "%s_0%d_%s" % (finger, k, s), "head"))

# Points for the mesh (not joints): name, rig, bone, head or tail.
TIPS = [
    ("head_top", "ge", "head", "tail"),
    ("chin", "def", "jaw", "tail"),
    ("left_toe", "ge", "ball_l", "tail"),
    ("right_toe", "ge", "ball_r", "tail"),
]
for side, s in (("left", "l"), ("right", "r")):
    for finger in FINGERS:
        TIPS.append(("%s_%s_tip" % (side, finger), "ge", "%s_03_%s" % (finger, s), "tail"))


def to_smplx(p):
    # "+ 0.0" turns -0.0 into 0.0 so the printed table has no "-0.00000000".
    return [p[0] + 0.0, p[2] + 0.0, -p[1] + 0.0]


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def add(a, b):
    return [a[i] + b[i] for i in range(3)]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def norm(a):
    return math.sqrt(dot(a, a))


def shortest_arc(u, v):
    """Rotation matrix (rows) turning direction u onto direction v (Rodrigues)."""
    u = [x / norm(u) for x in u]
    v = [x / norm(v) for x in v]
    axis = cross(u, v)
    s = norm(axis)
    c = dot(u, v)
    if s < 1e-12:
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    k = [x / s for x in axis]
    K = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]]
    K2 = [[sum(K[i][m] * K[m][j] for m in range(3)) for j in range(3)] for i in range(3)]
    return [[(1.0 if i == j else 0.0) + s * K[i][j] + (1.0 - c) * K2[i][j] for j in range(3)]
            for i in range(3)]


def rotate_about(R, centre, p):
    d = sub(p, centre)
    return add(centre, [dot(R[i], d) for i in range(3)])


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    folder = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        here, "..", "..", "shared", "data", "skeleton-cc0", "rigs", "standard")
    rigs = {}
    for key, name in (("ge", "rig.game_engine.json"), ("def", "rig.default.json")):
        with open(os.path.join(folder, name)) as f:
            rigs[key] = json.load(f)

    def point(rig, bone, end):
        return to_smplx(rigs[rig][bone][end]["default_position"])

    joints = {name: point(rig, bone, end) for name, rig, bone, end in JOINTS}
    tips = {name: point(rig, bone, end) for name, rig, bone, end in TIPS}

    for side, sign in (("left", 1.0), ("right", -1.0)):
        # Everything that moves with the arm: elbow, wrist, fingers, finger tips.
        moving = [n for n in joints if n.startswith(side + "_") and
                  (n.endswith("elbow") or n.endswith("wrist") or any(f in n for f in FINGERS))]
        tip_moving = [n for n in tips if n.startswith(side + "_") and n.endswith("_tip")]
        shoulder = joints[side + "_shoulder"]
        R1 = shortest_arc(sub(joints[side + "_elbow"], shoulder), [sign, 0.0, 0.0])
        for n in moving:
            joints[n] = rotate_about(R1, shoulder, joints[n])
        for n in tip_moving:
            tips[n] = rotate_about(R1, shoulder, tips[n])
        elbow = joints[side + "_elbow"]
        R2 = shortest_arc(sub(joints[side + "_wrist"], elbow), [sign, 0.0, 0.0])
        for n in moving:
            if not n.endswith("elbow"):
                joints[n] = rotate_about(R2, elbow, joints[n])
        for n in tip_moving:
            tips[n] = rotate_about(R2, elbow, tips[n])

    out = sys.stdout
    out.write("// Generated by scripts/derive_standin.py from the CC0 MakeHuman rigs\n")
    out.write("// (skeleton-cc0/rigs/standard/rig.game_engine.json + rig.default.json); do not edit by\n")
    out.write("// hand, re-run the script. Metres, SMPL-X model space (y up, facing +z, +x = body left),\n")
    out.write("// arms turned into the T-pose. The origin is MakeHuman's: pelvis at y = +0.056, ball\n")
    out.write("// joints at y = -0.81; standin.cpp moves the built model down to stand BEAT2 clips on y = 0.\n")
    out.write("// A table of numbers on purpose: the stand-in must work without the shared data folder.\n")
    out.write('#include "standin_skeleton.h"\n\n')
    out.write("namespace sh::body::standin {\n\n")
    out.write("const std::array<Point, motion::kNumJoints> kRestJoints = {{\n")
    for i, (name, _, bone, end) in enumerate(JOINTS):
        p = [c + 0.0 for c in joints[name]]
        out.write("    {%.8f, %.8f, %.8f},  // %2d %s <- %s %s\n" % (p[0], p[1], p[2], i, name, bone, end))
    out.write("}};\n\n")
    out.write("const std::array<NamedPoint, kNumTips> kTips = {{\n")
    for name, _, bone, end in TIPS:
        p = [c + 0.0 for c in tips[name]]
        out.write('    {"%s", {%.8f, %.8f, %.8f}},  // %s %s\n' % (name, p[0], p[1], p[2], bone, end))
    out.write("}};\n\n")
    out.write("}  // namespace sh::body::standin\n")


if __name__ == "__main__":
    main()
