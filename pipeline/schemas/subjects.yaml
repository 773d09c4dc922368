# Contract of the `subjects` table (written by `mocap-ioc retarget`).
name: subjects
version: "1"
row: one person of one take (take × subject), as calibrated for retargeting
sorted_by: [take, subject]
frame: segment lengths in metres; the rest posture in the 15-DoF model's coordinates (radians, pelvis in metres); for side = left, of the right-arm model in the world mirrored y → −y (pipeline/human/mirror.py)
fields:
  - name: take
    type: string
    unit: null
    meaning: the take the subject was calibrated in
  - name: subject
    type: string
    unit: null
    meaning: the person (manifest subject name)
  - name: lumbar
    type: double
    unit: m
    meaning: "segment length: hip-joint-centre midpoint (pelvis origin) to the lumbosacral joint"
  - name: trunk
    type: double
    unit: m
    meaning: "segment length: lumbosacral joint to the neck base (midpoint of the shoulder joint centres)"
  - name: neck
    type: double
    unit: m
    meaning: "segment length: neck base to the head centre (eye level)"
  - name: shoulder_width
    type: double
    unit: m
    meaning: "segment length: between the two shoulder joint centres"
  - name: upper_arm
    type: double
    unit: m
    meaning: "segment length: shoulder to elbow joint centre"
  - name: forearm
    type: double
    unit: m
    meaning: "segment length: elbow to wrist joint centre"
  - name: hand
    type: double
    unit: m
    meaning: "segment length: wrist joint centre to the grasp point in the palm"
  - name: mass
    type: double
    unit: kg
    meaning: body mass (from the manifest or the default 75 kg; not measured)
  - name: rest_pelvis_tx
    type: double
    unit: m
    meaning: "rest posture: pelvis_tx (median over the hanging-arm window; with a static trial, over the take's stillest window)"
  - name: rest_pelvis_ty
    type: double
    unit: m
    meaning: "rest posture: pelvis_ty (median over the hanging-arm window)"
  - name: rest_pelvis_tz
    type: double
    unit: m
    meaning: "rest posture: pelvis_tz (median over the hanging-arm window)"
  - name: rest_pelvis_yaw
    type: double
    unit: rad
    meaning: "rest posture: pelvis_yaw (median over the hanging-arm window)"
  - name: rest_pelvis_pitch
    type: double
    unit: rad
    meaning: "rest posture: pelvis_pitch (median over the hanging-arm window)"
  - name: rest_pelvis_roll
    type: double
    unit: rad
    meaning: "rest posture: pelvis_roll (median over the hanging-arm window)"
  - name: rest_torso_flexion
    type: double
    unit: rad
    meaning: "rest posture: torso_flexion (median over the hanging-arm window)"
  - name: rest_torso_bend
    type: double
    unit: rad
    meaning: "rest posture: torso_bend (median over the hanging-arm window)"
  - name: rest_torso_rotation
    type: double
    unit: rad
    meaning: "rest posture: torso_rotation (median over the hanging-arm window)"
  - name: rest_shoulder_flexion
    type: double
    unit: rad
    meaning: "rest posture: shoulder_flexion (median over the hanging-arm window)"
  - name: rest_shoulder_abduction
    type: double
    unit: rad
    meaning: "rest posture: shoulder_abduction (median over the hanging-arm window)"
  - name: rest_shoulder_rotation
    type: double
    unit: rad
    meaning: "rest posture: shoulder_rotation (median over the hanging-arm window)"
  - name: rest_elbow_flexion
    type: double
    unit: rad
    meaning: "rest posture: elbow_flexion (median over the hanging-arm window)"
  - name: rest_wrist_flexion
    type: double
    unit: rad
    meaning: "rest posture: wrist_flexion (median over the hanging-arm window)"
  - name: rest_wrist_deviation
    type: double
    unit: rad
    meaning: "rest posture: wrist_deviation (median over the hanging-arm window)"
  - name: calibration_rms_m
    type: double
    unit: m
    meaning: RMS marker error over the calibration window's frames (or the static trial's) after calibration
  - name: scaling_rms_m
    type: double
    unit: m
    meaning: RMS marker error of the segment-length fit with the marker set's default offsets
  - name: markerset
    type: string
    unit: null
    meaning: the marker set used (a file in pipeline/schemas/markersets/)
  - name: side
    type: string
    unit: null
    meaning: "the reaching arm: right, or left (retargeted by mirroring)"
  - name: calibration_start_ns
    type: int64
    unit: ns
    meaning: first frame time of the calibration window
  - name: calibration_end_ns
    type: int64
    unit: ns
    meaning: last frame time of the calibration window
  - name: calibration_kind
    type: string
    unit: null
    meaning: "how the window was found: rest, t-pose, still or given; static: the take's static trial (cluster marker sets, whose joint centres come from its landmarks)"
  - name: marker_offsets
    type: string
    unit: null
    meaning: "JSON {point: [x, y, z]}: each followed point's calibrated local offset in its segment frame (m)"
  - name: marker_residuals_m
    type: string
    unit: null
    meaning: "JSON {point: metres}: each followed point's median distance from the model over the take (which markers the model fits worst)"
  - name: valid_fraction
    type: double
    unit: null
    meaning: fraction of the subject's frames marked valid in the joints table
  - name: stature_m
    type: double
    unit: m
    meaning: the stature the anthropometric bounds were checked against (the manifest's, else the median of the statures the fitted segments the markers measure imply, L / Drillis-Contini fraction)
  - name: motion_rms_m
    type: double
    unit: m
    meaning: RMS marker error of the IK over all the take's frames
  - name: overfit
    type: bool
    unit: null
    meaning: "the calibration fits far better than the motion: motion_rms_m above retarget.overfit_ratio × calibration_rms_m and above 1 cm (a warning, printed by retarget)"
  - name: unobserved_segments
    type: string
    unit: null
    meaning: "comma-separated model segments (pelvis, thorax, head, upper_arm, forearm, hand) no point of the marker set was seen on in the take; empty when every segment was"
  - name: held_joints
    type: string
    unit: null
    meaning: "comma-separated joints held at the rest posture by the prior because no marker observes them (the torso joints of a body without pelvis markers, whose thorax pose the pelvis joints carry)"
  - name: cluster_rigidity_m
    type: string
    unit: null
    meaning: "JSON {cluster: metres}: each cluster's median rigidity residual over the take (pipeline/retarget/cast.py); {} for sets without clusters"
  - name: calibration_posture
    type: string
    unit: null
    meaning: "JSON {joint: rad (m for the pelvis translations)}: the posture fitted to the calibration window's mean markers (with a static trial: the static posture, which labs often take as their angles' zero)"
