# Segment-pose input: an OptiTrack Motive upper-body skeleton (the KTH handover layout: hip, ab, chest,
# neck, head, R/L Shoulder, UArm, FArm, Hand). Each segment's origin is a joint centre and is followed as
# a point; its orientation is followed through virtual markers along its axes, whose local offsets the
# calibration measures (Motive's bone axes are not the model's).
#
# Offsets are in the segment's joint frame with the body at q = 0 (x forward, y left, z up, arm hanging):
# `at` multiplies segment lengths, `offset` is a constant (m). Motive's spine bends at ab and chest; the
# model's torso has one joint at the lumbosacral joint, so ab, chest and neck all ride the thorax.
name: optitrack_skeleton
description: OptiTrack Motive skeleton segment poses (hip, ab, chest, neck, head, shoulders, right arm).
bodies:
  hip: {segment: pelvis}                                                                 # pelvis, origin between the hip joints
  ab: {segment: thorax, orientation_weight: 0.5}                                         # lower spine joint (lumbosacral)
  chest: {segment: thorax, at: {trunk: [0, 0, 0.45]}}                                    # mid-thoracic spine joint
  neck: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [0, 0, 0.05], orientation_weight: 0.5}   # base of the neck (C7/T1)
  head: {segment: head, at: {trunk: [0, 0, 1], neck: [0, 0, 0.8]}, orientation_weight: 0.2}  # base of the skull (the neck turns it: its axes count little)
  RShoulder: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [0, -0.03, 0.005], orientation_weight: 0, mirror: LShoulder}  # medial end of the right clavicle
  LShoulder: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [0, 0.03, 0.005], orientation_weight: 0, mirror: RShoulder}   # medial end of the left clavicle
  RUArm: {segment: upper_arm, mirror: LUArm}                                             # right shoulder joint centre; the upper arm's axes
  LUArm: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, 0.5, 0]}, orientation_weight: 0, mirror: RUArm}  # left shoulder joint centre (the left arm is not modelled)
  RFArm: {segment: forearm, orientation_weight: 0.3, mirror: LFArm}                      # right elbow centre; forearm axes (include pronation, not modelled)
  RHand: {segment: hand, mirror: LHand}                                                  # right wrist centre; the hand's axes
