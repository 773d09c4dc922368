# Contract of the `joints` table (written by `mocap-ioc retarget`).
name: joints
version: "1"
row: one person's configuration in one frame of one take (take × frame × subject)
sorted_by: [take, subject, frame]
frame: the 15-DoF model's coordinates (radians, pelvis translation in metres, world z up); for a subject with side = left, the right-arm model in the world mirrored y → −y (map model points back with pipeline.human.mirror.mirror_points)
fields:
  - name: take
    type: string
    unit: null
    meaning: the take
  - name: time_ns
    type: int64
    unit: ns
    meaning: time since the start of the log
  - name: frame
    type: int64
    unit: null
    meaning: "the markers table's frame index (for pose-only subjects: index among the subject's pose times)"
  - name: subject
    type: string
    unit: null
    meaning: the person
  - name: pelvis_tx
    type: double
    unit: m
    meaning: joint pelvis_tx (pipeline/human/joints.py)
  - name: pelvis_ty
    type: double
    unit: m
    meaning: joint pelvis_ty (pipeline/human/joints.py)
  - name: pelvis_tz
    type: double
    unit: m
    meaning: joint pelvis_tz (pipeline/human/joints.py)
  - name: pelvis_yaw
    type: double
    unit: rad
    meaning: joint pelvis_yaw (pipeline/human/joints.py)
  - name: pelvis_pitch
    type: double
    unit: rad
    meaning: joint pelvis_pitch (pipeline/human/joints.py)
  - name: pelvis_roll
    type: double
    unit: rad
    meaning: joint pelvis_roll (pipeline/human/joints.py)
  - name: torso_flexion
    type: double
    unit: rad
    meaning: joint torso_flexion (pipeline/human/joints.py)
  - name: torso_bend
    type: double
    unit: rad
    meaning: joint torso_bend (pipeline/human/joints.py)
  - name: torso_rotation
    type: double
    unit: rad
    meaning: joint torso_rotation (pipeline/human/joints.py)
  - name: shoulder_flexion
    type: double
    unit: rad
    meaning: joint shoulder_flexion (pipeline/human/joints.py)
  - name: shoulder_abduction
    type: double
    unit: rad
    meaning: joint shoulder_abduction (pipeline/human/joints.py)
  - name: shoulder_rotation
    type: double
    unit: rad
    meaning: joint shoulder_rotation (pipeline/human/joints.py)
  - name: elbow_flexion
    type: double
    unit: rad
    meaning: joint elbow_flexion (pipeline/human/joints.py)
  - name: wrist_flexion
    type: double
    unit: rad
    meaning: joint wrist_flexion (pipeline/human/joints.py)
  - name: wrist_deviation
    type: double
    unit: rad
    meaning: joint wrist_deviation (pipeline/human/joints.py)
  - name: ik_rms_m
    type: double
    unit: m
    meaning: RMS distance between model and measured markers over the markers seen in the frame
  - name: valid
    type: bool
    unit: null
    meaning: false where too few markers are seen (gaps longer than the bridging limit) or the residual exceeds the limit
  - name: observed_pelvis_tx
    type: bool
    unit: null
    meaning: "pelvis_tx is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_pelvis_ty
    type: bool
    unit: null
    meaning: "pelvis_ty is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_pelvis_tz
    type: bool
    unit: null
    meaning: "pelvis_tz is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_pelvis_yaw
    type: bool
    unit: null
    meaning: "pelvis_yaw is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_pelvis_pitch
    type: bool
    unit: null
    meaning: "pelvis_pitch is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_pelvis_roll
    type: bool
    unit: null
    meaning: "pelvis_roll is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_torso_flexion
    type: bool
    unit: null
    meaning: "torso_flexion is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_torso_bend
    type: bool
    unit: null
    meaning: "torso_bend is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_torso_rotation
    type: bool
    unit: null
    meaning: "torso_rotation is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_shoulder_flexion
    type: bool
    unit: null
    meaning: "shoulder_flexion is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_shoulder_abduction
    type: bool
    unit: null
    meaning: "shoulder_abduction is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_shoulder_rotation
    type: bool
    unit: null
    meaning: "shoulder_rotation is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_elbow_flexion
    type: bool
    unit: null
    meaning: "elbow_flexion is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_wrist_flexion
    type: bool
    unit: null
    meaning: "wrist_flexion is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: observed_wrist_deviation
    type: bool
    unit: null
    meaning: "wrist_deviation is observed in the frame: markers are seen on the segments on both sides of it (the pelvis pose: on the pelvis) and the set does not hold it; false: the value is the posture prior's (a held joint) or carried from neighbouring frames, not measured"
  - name: cluster_rms_m
    type: double
    unit: m
    meaning: "cluster marker sets (CAST): the largest rigidity residual over the subject's clusters in the frame, the RMS distance of a cluster's markers from its static shape after the least-squares rigid fit (pipeline/retarget/cast.py); null for sets without clusters or where no cluster is fitted"
