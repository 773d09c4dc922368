# Contract of the `contexts` table (written by `mocap-ioc segment`).
name: contexts
version: "1"
row: one demonstration's context at its first waypoint
sorted_by: [demo_id]
frame: "the active person's model world (mirrored y -> -y for a left-arm reach)"
extra_fields: "obj_<name>_x, obj_<name>_y, obj_<name>_z (double, m) for every object of the takes; NaN where the object is not in the take or not seen"
fields:
  - name: demo_id
    type: int64
    unit: null
    meaning: "the demonstration"
  - name: reach_id
    type: int64
    unit: null
    meaning: "its reach"
  - name: time_ns
    type: int64
    unit: ns
    meaning: "time of the demonstration's first waypoint"
  - name: mirrored
    type: bool
    unit: null
    meaning: "true for a left-arm reach (everything mirrored)"
  - name: passive_pelvis_tx
    type: double
    unit: m
    meaning: "the partner's joint pelvis_tx at time_ns (NaN without a partner)"
  - name: passive_pelvis_ty
    type: double
    unit: m
    meaning: "the partner's joint pelvis_ty at time_ns (NaN without a partner)"
  - name: passive_pelvis_tz
    type: double
    unit: m
    meaning: "the partner's joint pelvis_tz at time_ns (NaN without a partner)"
  - name: passive_pelvis_yaw
    type: double
    unit: rad
    meaning: "the partner's joint pelvis_yaw at time_ns (NaN without a partner)"
  - name: passive_pelvis_pitch
    type: double
    unit: rad
    meaning: "the partner's joint pelvis_pitch at time_ns (NaN without a partner)"
  - name: passive_pelvis_roll
    type: double
    unit: rad
    meaning: "the partner's joint pelvis_roll at time_ns (NaN without a partner)"
  - name: passive_torso_flexion
    type: double
    unit: rad
    meaning: "the partner's joint torso_flexion at time_ns (NaN without a partner)"
  - name: passive_torso_bend
    type: double
    unit: rad
    meaning: "the partner's joint torso_bend at time_ns (NaN without a partner)"
  - name: passive_torso_rotation
    type: double
    unit: rad
    meaning: "the partner's joint torso_rotation at time_ns (NaN without a partner)"
  - name: passive_shoulder_flexion
    type: double
    unit: rad
    meaning: "the partner's joint shoulder_flexion at time_ns (NaN without a partner)"
  - name: passive_shoulder_abduction
    type: double
    unit: rad
    meaning: "the partner's joint shoulder_abduction at time_ns (NaN without a partner)"
  - name: passive_shoulder_rotation
    type: double
    unit: rad
    meaning: "the partner's joint shoulder_rotation at time_ns (NaN without a partner)"
  - name: passive_elbow_flexion
    type: double
    unit: rad
    meaning: "the partner's joint elbow_flexion at time_ns (NaN without a partner)"
  - name: passive_wrist_flexion
    type: double
    unit: rad
    meaning: "the partner's joint wrist_flexion at time_ns (NaN without a partner)"
  - name: passive_wrist_deviation
    type: double
    unit: rad
    meaning: "the partner's joint wrist_deviation at time_ns (NaN without a partner)"
  - name: active_body_lumbar
    type: double
    unit: m
    meaning: "the active person's lumbar (pipeline.human.body.Body)"
  - name: active_body_trunk
    type: double
    unit: m
    meaning: "the active person's trunk (pipeline.human.body.Body)"
  - name: active_body_neck
    type: double
    unit: m
    meaning: "the active person's neck (pipeline.human.body.Body)"
  - name: active_body_shoulder_width
    type: double
    unit: m
    meaning: "the active person's shoulder_width (pipeline.human.body.Body)"
  - name: active_body_upper_arm
    type: double
    unit: m
    meaning: "the active person's upper_arm (pipeline.human.body.Body)"
  - name: active_body_forearm
    type: double
    unit: m
    meaning: "the active person's forearm (pipeline.human.body.Body)"
  - name: active_body_hand
    type: double
    unit: m
    meaning: "the active person's hand (pipeline.human.body.Body)"
  - name: active_body_mass
    type: double
    unit: kg
    meaning: "the active person's mass (pipeline.human.body.Body)"
  - name: passive_body_lumbar
    type: double
    unit: m
    meaning: "the passive person's lumbar (pipeline.human.body.Body)"
  - name: passive_body_trunk
    type: double
    unit: m
    meaning: "the passive person's trunk (pipeline.human.body.Body)"
  - name: passive_body_neck
    type: double
    unit: m
    meaning: "the passive person's neck (pipeline.human.body.Body)"
  - name: passive_body_shoulder_width
    type: double
    unit: m
    meaning: "the passive person's shoulder_width (pipeline.human.body.Body)"
  - name: passive_body_upper_arm
    type: double
    unit: m
    meaning: "the passive person's upper_arm (pipeline.human.body.Body)"
  - name: passive_body_forearm
    type: double
    unit: m
    meaning: "the passive person's forearm (pipeline.human.body.Body)"
  - name: passive_body_hand
    type: double
    unit: m
    meaning: "the passive person's hand (pipeline.human.body.Body)"
  - name: passive_body_mass
    type: double
    unit: kg
    meaning: "the passive person's mass (pipeline.human.body.Body)"
