# Contract of the `demos` table (written by `mocap-ioc segment`).
name: demos
version: "1"
row: one waypoint of one demonstration (a receding-horizon cut of a reach, resampled to N waypoints)
sorted_by: [demo_id, i]
frame: "the active person's 15-DoF coordinates (for a left-arm reach, of the right-arm model in the mirrored world)"
fields:
  - name: demo_id
    type: int64
    unit: null
    meaning: "id of the demonstration (one row of contexts)"
  - name: reach_id
    type: int64
    unit: null
    meaning: "the reach it is cut from"
  - name: cut
    type: int64
    unit: null
    meaning: "frames from the reach's start to the demonstration's start (0, step, 2 step, ...)"
  - name: i
    type: int64
    unit: null
    meaning: "waypoint index 0..N-1, equally spaced in time"
  - name: time_ns
    type: int64
    unit: ns
    meaning: "time of the waypoint"
  - name: pelvis_tx
    type: double
    unit: m
    meaning: "joint pelvis_tx (pipeline/human/joints.py)"
  - name: pelvis_ty
    type: double
    unit: m
    meaning: "joint pelvis_ty (pipeline/human/joints.py)"
  - name: pelvis_tz
    type: double
    unit: m
    meaning: "joint pelvis_tz (pipeline/human/joints.py)"
  - name: pelvis_yaw
    type: double
    unit: rad
    meaning: "joint pelvis_yaw (pipeline/human/joints.py)"
  - name: pelvis_pitch
    type: double
    unit: rad
    meaning: "joint pelvis_pitch (pipeline/human/joints.py)"
  - name: pelvis_roll
    type: double
    unit: rad
    meaning: "joint pelvis_roll (pipeline/human/joints.py)"
  - name: torso_flexion
    type: double
    unit: rad
    meaning: "joint torso_flexion (pipeline/human/joints.py)"
  - name: torso_bend
    type: double
    unit: rad
    meaning: "joint torso_bend (pipeline/human/joints.py)"
  - name: torso_rotation
    type: double
    unit: rad
    meaning: "joint torso_rotation (pipeline/human/joints.py)"
  - name: shoulder_flexion
    type: double
    unit: rad
    meaning: "joint shoulder_flexion (pipeline/human/joints.py)"
  - name: shoulder_abduction
    type: double
    unit: rad
    meaning: "joint shoulder_abduction (pipeline/human/joints.py)"
  - name: shoulder_rotation
    type: double
    unit: rad
    meaning: "joint shoulder_rotation (pipeline/human/joints.py)"
  - name: elbow_flexion
    type: double
    unit: rad
    meaning: "joint elbow_flexion (pipeline/human/joints.py)"
  - name: wrist_flexion
    type: double
    unit: rad
    meaning: "joint wrist_flexion (pipeline/human/joints.py)"
  - name: wrist_deviation
    type: double
    unit: rad
    meaning: "joint wrist_deviation (pipeline/human/joints.py)"
