# The OpenSim walking2.c3d gait set (Plug-in-Gait-like, thigh and shank clusters, computed joint
# centres) on SMPL-X joints; offsets placed by hand on the stand-in, refined per subject by stage one.
name: opensim-walking
skin_distance: 0.0095
markers:
  - {name: T10, joint: spine2, offset: [0, 0, -0.12]}
  - {name: C7, joint: spine3, at: neck, offset: [0, -0.01, -0.095]}
  - {name: STRN, joint: spine3, offset: [0, -0.02, 0.14]}
  - {name: CLAV, joint: spine3, at: neck, offset: [0, -0.06, 0.075]}
  - {name: LASI, joint: pelvis, at: left_hip, offset: [0.03, 0.085, 0.11]}
  - {name: LPSI, joint: pelvis, at: left_hip, offset: [-0.055, 0.1, -0.1]}
  - {name: LFHD, joint: head, offset: [0.045, 0.125, 0.095]}
  - {name: LBHD, joint: head, offset: [0.045, 0.11, -0.09]}
  - {name: LTH1, joint: left_hip, offset: [0.08, -0.15, 0.02]}
  - {name: LTH2, joint: left_hip, offset: [0.085, -0.22, 0.05]}
  - {name: LTH3, joint: left_hip, offset: [0.08, -0.25, -0.01]}
  - {name: LTB1, joint: left_knee, offset: [0.07, -0.12, 0.03]}
  - {name: LTB2, joint: left_knee, offset: [0.075, -0.2, 0.05]}
  - {name: LTB3, joint: left_knee, offset: [0.07, -0.22, 0]}
  - {name: LLFC, joint: left_hip, at: left_knee, offset: [0.05, 0, 0]}
  - {name: LMFC, joint: left_hip, at: left_knee, offset: [-0.05, 0, 0]}
  - {name: LLMAL, joint: left_knee, at: left_ankle, offset: [0.04, 0, 0]}
  - {name: LMMAL, joint: left_knee, at: left_ankle, offset: [-0.035, 0, 0]}
  - {name: LCAL, joint: left_ankle, offset: [0, -0.045, -0.065]}
  - {name: LMT1, joint: left_ankle, at: left_foot, offset: [-0.03, 0, -0.01]}
  - {name: LMT2, joint: left_ankle, at: left_foot, offset: [0.005, 0.015, 0]}
  - {name: LHJC, joint: left_hip, offset: [0, 0, 0]}
  - {name: LKJC, joint: left_knee, offset: [0, 0, 0]}
  - {name: LAJC, joint: left_ankle, offset: [0, 0, 0]}
  - {name: RASI, joint: pelvis, at: right_hip, offset: [-0.03, 0.085, 0.11]}
  - {name: RPSI, joint: pelvis, at: right_hip, offset: [0.055, 0.1, -0.1]}
  - {name: RFHD, joint: head, offset: [-0.045, 0.125, 0.095]}
  - {name: RBHD, joint: head, offset: [-0.045, 0.11, -0.09]}
  - {name: RTH1, joint: right_hip, offset: [-0.08, -0.15, 0.02]}
  - {name: RTH2, joint: right_hip, offset: [-0.085, -0.22, 0.05]}
  - {name: RTH3, joint: right_hip, offset: [-0.08, -0.25, -0.01]}
  - {name: RTB1, joint: right_knee, offset: [-0.07, -0.12, 0.03]}
  - {name: RTB2, joint: right_knee, offset: [-0.075, -0.2, 0.05]}
  - {name: RTB3, joint: right_knee, offset: [-0.07, -0.22, 0]}
  - {name: RLFC, joint: right_hip, at: right_knee, offset: [-0.05, 0, 0]}
  - {name: RMFC, joint: right_hip, at: right_knee, offset: [0.05, 0, 0]}
  - {name: RLMAL, joint: right_knee, at: right_ankle, offset: [-0.04, 0, 0]}
  - {name: RMMAL, joint: right_knee, at: right_ankle, offset: [0.035, 0, 0]}
  - {name: RCAL, joint: right_ankle, offset: [0, -0.045, -0.065]}
  - {name: RMT1, joint: right_ankle, at: right_foot, offset: [0.03, 0, -0.01]}
  - {name: RMT2, joint: right_ankle, at: right_foot, offset: [-0.005, 0.015, 0]}
  - {name: RHJC, joint: right_hip, offset: [0, 0, 0]}
  - {name: RKJC, joint: right_knee, offset: [0, 0, 0]}
  - {name: RAJC, joint: right_ankle, offset: [0, 0, 0]}
