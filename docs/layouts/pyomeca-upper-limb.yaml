# A layout file for the upper-limb set of pyomeca's markers_analogs.c3d (Vicon; subject
# "Daphnee": pelvis, thorax, right clavicle, scapula, humerus, forearm and hand). The subject is
# seated; the legs carry no markers and keep the prior's pose. Offsets (metres, SMPL-X rest
# frame: +X the body's left, Y up, +Z forward) were placed by hand over the landmarks on the
# stand-in's skeleton; stage one refines them. The box markers ("boite:") are not in the layout
# and are ignored.
name: pyomeca-upper-limb
skin_distance: 0.0095
markers:
  - {name: ASISr, joint: pelvis, at: right_hip, offset: [-0.03, 0.085, 0.11]}
  - {name: ASISl, joint: pelvis, at: left_hip, offset: [0.03, 0.085, 0.11]}
  - {name: PSISr, joint: pelvis, at: right_hip, offset: [0.055, 0.10, -0.10]}
  - {name: PSISl, joint: pelvis, at: left_hip, offset: [-0.055, 0.10, -0.10]}
  - {name: STER, joint: spine3, at: neck, offset: [0.0, -0.05, 0.08]}
  - {name: STERr, joint: spine3, at: neck, offset: [-0.02, -0.06, 0.08]}
  - {name: STERl, joint: spine3, at: neck, offset: [0.02, -0.06, 0.08]}
  - {name: XIPH, joint: spine3, offset: [0.0, -0.12, 0.13]}
  - {name: T1, joint: spine3, at: neck, offset: [0.0, 0.0, -0.09]}
  - {name: T10, joint: spine2, offset: [0.0, 0.0, -0.12]}
  - {name: CLAV_SC, joint: right_collar, offset: [-0.01, 0.01, 0.05]}
  - {name: CLAVm, joint: right_collar, offset: [-0.04, 0.02, 0.05]}
  - {name: CLAV_ant, joint: right_collar, offset: [-0.07, 0.0, 0.06]}
  - {name: CLAV_post, joint: right_collar, offset: [-0.08, 0.03, 0.02]}
  - {name: CLAVl, joint: right_collar, offset: [-0.10, 0.03, 0.04]}
  - {name: CLAV_AC, joint: right_collar, at: right_shoulder, offset: [0.03, 0.05, 0.0]}
  - {name: ACRO_tip, joint: right_collar, at: right_shoulder, offset: [0.0, 0.06, 0.0]}
  - {name: SCAP_AA, joint: right_collar, at: right_shoulder, offset: [0.01, 0.04, -0.05]}
  - {name: SCAPl, joint: right_collar, offset: [-0.12, 0.02, -0.08]}
  - {name: SCAPm, joint: right_collar, offset: [-0.08, 0.0, -0.10]}
  - {name: SCAP_CP, joint: right_collar, at: right_shoulder, offset: [0.03, 0.0, 0.05]}
  - {name: SCAP_RS, joint: right_collar, offset: [-0.05, -0.02, -0.11]}
  - {name: SCAP_SA, joint: right_collar, offset: [-0.06, 0.02, -0.10]}
  - {name: SCAP_IA, joint: right_collar, offset: [-0.07, -0.14, -0.10]}
  - {name: DELT, joint: right_shoulder, offset: [-0.08, 0.03, 0.02]}
  - {name: ARMl, joint: right_shoulder, offset: [-0.13, 0.04, 0.0]}
  - {name: ARMm, joint: right_shoulder, offset: [-0.13, -0.04, 0.0]}
  - {name: ARMp_up, joint: right_shoulder, offset: [-0.10, 0.0, -0.045]}
  - {name: ARMp_do, joint: right_shoulder, offset: [-0.18, 0.0, -0.045]}
  - {name: EPICl, joint: right_shoulder, at: right_elbow, offset: [0.0, 0.0, 0.035]}
  - {name: EPICm, joint: right_shoulder, at: right_elbow, offset: [0.0, 0.0, -0.035]}
  - {name: LARMm, joint: right_elbow, offset: [-0.10, -0.03, 0.0]}
  - {name: LARMl, joint: right_elbow, offset: [-0.10, 0.03, 0.0]}
  - {name: LARM_elb, joint: right_elbow, offset: [0.02, 0.0, -0.03]}
  - {name: LARM_ant, joint: right_elbow, offset: [-0.08, 0.0, 0.04]}
  - {name: STYLr, joint: right_elbow, at: right_wrist, offset: [0.0, 0.0, 0.03]}
  - {name: STYLr_up, joint: right_elbow, at: right_wrist, offset: [0.03, 0.01, 0.03]}
  - {name: STYLu, joint: right_elbow, at: right_wrist, offset: [0.0, 0.0, -0.03]}
  - {name: WRIST, joint: right_wrist, offset: [0.0, 0.03, 0.0]}
  - {name: INDEX, joint: right_wrist, offset: [-0.08, 0.01, 0.03]}
  - {name: LASTC, joint: right_wrist, offset: [-0.07, 0.01, -0.03]}
  - {name: MEDH, joint: right_wrist, offset: [-0.04, 0.02, 0.0]}
  - {name: LATH, joint: right_wrist, offset: [-0.03, 0.0, 0.035]}
