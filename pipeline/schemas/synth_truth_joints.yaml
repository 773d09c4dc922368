# Contract of the `synth_truth_joints` table (LOG.truth.parquet, written by `mocap-ioc synth`): the true
# configurations the session's markers were made from, in the `joints` table's layout.
name: synth_truth_joints
version: "1"
row: one frame of one subject
fields:
  - {name: take, type: string, unit: null, meaning: the take (log) name}
  - {name: time_ns, type: int64, unit: ns, meaning: time since the log start}
  - {name: frame, type: int64, unit: null, meaning: frame index}
  - {name: subject, type: string, unit: null, meaning: the person}
  - {name: pelvis_tx, type: double, unit: m, meaning: the joint pelvis_tx of the true configuration}
  - {name: pelvis_ty, type: double, unit: m, meaning: the joint pelvis_ty of the true configuration}
  - {name: pelvis_tz, type: double, unit: m, meaning: the joint pelvis_tz of the true configuration}
  - {name: pelvis_yaw, type: double, unit: rad, meaning: the joint pelvis_yaw of the true configuration}
  - {name: pelvis_pitch, type: double, unit: rad, meaning: the joint pelvis_pitch of the true configuration}
  - {name: pelvis_roll, type: double, unit: rad, meaning: the joint pelvis_roll of the true configuration}
  - {name: torso_flexion, type: double, unit: rad, meaning: the joint torso_flexion of the true configuration}
  - {name: torso_bend, type: double, unit: rad, meaning: the joint torso_bend of the true configuration}
  - {name: torso_rotation, type: double, unit: rad, meaning: the joint torso_rotation of the true configuration}
  - {name: shoulder_flexion, type: double, unit: rad, meaning: the joint shoulder_flexion of the true configuration}
  - {name: shoulder_abduction, type: double, unit: rad, meaning: the joint shoulder_abduction of the true configuration}
  - {name: shoulder_rotation, type: double, unit: rad, meaning: the joint shoulder_rotation of the true configuration}
  - {name: elbow_flexion, type: double, unit: rad, meaning: the joint elbow_flexion of the true configuration}
  - {name: wrist_flexion, type: double, unit: rad, meaning: the joint wrist_flexion of the true configuration}
  - {name: wrist_deviation, type: double, unit: rad, meaning: the joint wrist_deviation of the true configuration}
  - {name: ik_rms_m, type: double, unit: m, meaning: 0 (the truth has no IK residual)}
  - {name: valid, type: bool, unit: null, meaning: true}
