# Contract of the `synth_plans` table (LOG.plans.parquet, written by `mocap-ioc synth`): each reach's plan,
# polished to a stationary point of the true cost, before it was embedded in the session.
name: synth_plans
version: "1"
row: one waypoint of one reach's plan
fields:
  - {name: reach, type: int64, unit: null, meaning: the reach's index in the session}
  - {name: i, type: int64, unit: null, meaning: waypoint index from 0}
  - {name: time_ns, type: int64, unit: ns, meaning: time of the waypoint since the log start}
  - {name: pelvis_tx, type: double, unit: m, meaning: the joint pelvis_tx of the plan}
  - {name: pelvis_ty, type: double, unit: m, meaning: the joint pelvis_ty of the plan}
  - {name: pelvis_tz, type: double, unit: m, meaning: the joint pelvis_tz of the plan}
  - {name: pelvis_yaw, type: double, unit: rad, meaning: the joint pelvis_yaw of the plan}
  - {name: pelvis_pitch, type: double, unit: rad, meaning: the joint pelvis_pitch of the plan}
  - {name: pelvis_roll, type: double, unit: rad, meaning: the joint pelvis_roll of the plan}
  - {name: torso_flexion, type: double, unit: rad, meaning: the joint torso_flexion of the plan}
  - {name: torso_bend, type: double, unit: rad, meaning: the joint torso_bend of the plan}
  - {name: torso_rotation, type: double, unit: rad, meaning: the joint torso_rotation of the plan}
  - {name: shoulder_flexion, type: double, unit: rad, meaning: the joint shoulder_flexion of the plan}
  - {name: shoulder_abduction, type: double, unit: rad, meaning: the joint shoulder_abduction of the plan}
  - {name: shoulder_rotation, type: double, unit: rad, meaning: the joint shoulder_rotation of the plan}
  - {name: elbow_flexion, type: double, unit: rad, meaning: the joint elbow_flexion of the plan}
  - {name: wrist_flexion, type: double, unit: rad, meaning: the joint wrist_flexion of the plan}
  - {name: wrist_deviation, type: double, unit: rad, meaning: the joint wrist_deviation of the plan}
