# The set of the paper's human-human experiment (Mainprice et al. 2014): chest and sternum, shoulders,
# elbows and wrists with a marker on each side of the joint, palm markers front (palmar) and back
# (dorsal), and rigid bodies on the pelvis and the head.
#
# Offsets are in the segment's joint frame with the body at q = 0 (x forward, y left, z up, arm hanging,
# palm facing the midline, thumb forward): `at` multiplies segment lengths, `offset` is a constant (m).
# Frame origins: pelvis = hip-joint-centre midpoint; thorax = lumbosacral joint, neck base at trunk·z;
# upper_arm = shoulder joint centre; forearm = elbow centre; hand = wrist centre. Only the reaching arm is
# modelled; the other arm's markers come in through `mirror` when the left arm reaches.
name: authors
description: The paper's set - chest, sternum, shoulder/elbow/wrist/palm marker pairs, pelvis and head rigid bodies.
markers:
  Sternum: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [0.06, 0, 0]}     # jugular notch, top of the sternum
  Chest: {segment: thorax, at: {trunk: [0, 0, 0.6]}, offset: [0.10, 0, 0]}     # lower sternum, at the xiphoid
  # acromion, front and back edge (the scapula is not modelled; the markers ride the thorax)
  RShoulderFront: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [0.04, -0.01, 0.03], weight: 0.5, mirror: LShoulderFront}
  RShoulderBack: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [-0.05, -0.01, 0.03], weight: 0.5, mirror: LShoulderBack}
  LShoulderFront: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, 0.5, 0]}, offset: [0.04, 0.01, 0.03], weight: 0.5, mirror: RShoulderFront}
  LShoulderBack: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, 0.5, 0]}, offset: [-0.05, 0.01, 0.03], weight: 0.5, mirror: RShoulderBack}
  # elbow: lateral (out) and medial (in) epicondyles of the humerus
  RElbowOut: {segment: upper_arm, at: {upper_arm: [0, 0, -1]}, offset: [0, -0.033, 0], mirror: LElbowOut}
  RElbowIn: {segment: upper_arm, at: {upper_arm: [0, 0, -1]}, offset: [0, 0.033, 0], mirror: LElbowIn}
  # wrist: radial (out, thumb side) and ulnar (in) styloids
  RWristOut: {segment: forearm, at: {forearm: [0, 0, -1]}, offset: [0.025, 0, 0], mirror: LWristOut}
  RWristIn: {segment: forearm, at: {forearm: [0, 0, -1]}, offset: [-0.025, 0, 0], mirror: LWristIn}
  # palm: palmar (front) and dorsal (back) side of the metacarpals
  RPalmFront: {segment: hand, at: {hand: [0, 0, -0.6]}, offset: [0.01, 0.015, 0], mirror: LPalmFront}
  RPalmBack: {segment: hand, at: {hand: [0, 0, -0.6]}, offset: [0.01, -0.02, 0], mirror: LPalmBack}
bodies:
  Pelvis: {segment: pelvis, offset: [-0.12, 0, 0.1]}                                      # rigid-body cluster on the sacrum
  Head: {segment: head, at: {trunk: [0, 0, 1], neck: [0, 0, 1]}, offset: [0, 0, 0.12], orientation_weight: 0.2}  # cluster on a cap; the neck turns the head, so its axes count little
