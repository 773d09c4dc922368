# Vicon Plug-in Gait, upper body and pelvis (20 markers), on the right-arm reaching model.
#
# Offsets are in the segment's joint frame with the body at q = 0 (x forward, y left, z up, arm hanging,
# palm facing the midline, thumb forward): `at` multiplies segment lengths, `offset` is a constant (m).
# Frame origins: pelvis = hip-joint-centre midpoint; thorax = lumbosacral joint, with the neck base (the
# midpoint of the shoulder joint centres) at trunk·z; upper_arm = shoulder (glenohumeral) joint centre;
# forearm = elbow joint centre; hand = wrist joint centre. The left arm is not modelled: only its acromion
# marker (LSHO, on the thorax) is used, and the left-arm markers come in through `mirror` for left reaches.
name: plug_in_gait_upper
description: Vicon Plug-in Gait upper-body markers (head, thorax, right arm, pelvis); 20 markers.
markers:
  # pelvis: anterior / posterior superior iliac spines
  RASI: {segment: pelvis, offset: [0.05, -0.125, 0.075], mirror: LASI}
  LASI: {segment: pelvis, offset: [0.05, 0.125, 0.075], mirror: RASI}
  RPSI: {segment: pelvis, offset: [-0.11, -0.045, 0.095], mirror: LPSI}
  LPSI: {segment: pelvis, offset: [-0.11, 0.045, 0.095], mirror: RPSI}
  # thorax
  C7: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [-0.07, 0, 0.04]}     # spinous process of the 7th cervical vertebra
  T10: {segment: thorax, at: {trunk: [0, 0, 0.5]}, offset: [-0.11, 0, 0]}     # spinous process of the 10th thoracic vertebra
  CLAV: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [0.07, 0, 0]}       # jugular notch, where the clavicles meet the sternum
  STRN: {segment: thorax, at: {trunk: [0, 0, 0.6]}, offset: [0.10, 0, 0]}     # xiphoid process of the sternum
  # acromion (the scapula is not modelled, so the shoulder markers ride the thorax; they rise with the arm, hence the lower weight)
  RSHO: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [0, -0.005, 0.045], weight: 0.5, mirror: LSHO}
  LSHO: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, 0.5, 0]}, offset: [0, 0.005, 0.045], weight: 0.5, mirror: RSHO}
  # head (rigid on the trunk in the model, while the neck turns it: low weight, so the torso does not follow the
  # head; the head centre is at eye level, trunk + neck above the lumbosacral joint)
  RFHD: {segment: head, at: {trunk: [0, 0, 1], neck: [0, 0, 1]}, offset: [0.08, -0.05, 0.04], weight: 0.3, mirror: LFHD}   # right temple
  LFHD: {segment: head, at: {trunk: [0, 0, 1], neck: [0, 0, 1]}, offset: [0.08, 0.05, 0.04], weight: 0.3, mirror: RFHD}    # left temple
  RBHD: {segment: head, at: {trunk: [0, 0, 1], neck: [0, 0, 1]}, offset: [-0.09, -0.05, 0.03], weight: 0.3, mirror: LBHD}  # right back of the head
  LBHD: {segment: head, at: {trunk: [0, 0, 1], neck: [0, 0, 1]}, offset: [-0.09, 0.05, 0.03], weight: 0.3, mirror: RBHD}   # left back of the head
  # right upper arm
  RUPA: {segment: upper_arm, at: {upper_arm: [0, 0, -0.55]}, offset: [0, -0.05, 0], mirror: LUPA}   # lateral upper arm, between shoulder and elbow
  RELB: {segment: upper_arm, at: {upper_arm: [0, 0, -1]}, offset: [0, -0.035, 0], mirror: LELB}     # lateral epicondyle of the humerus
  # right forearm
  RFRM: {segment: forearm, at: {forearm: [0, 0, -0.5]}, offset: [0, -0.035, 0], mirror: LFRM}      # dorsal forearm, between elbow and wrist
  RWRA: {segment: forearm, at: {forearm: [0, 0, -1]}, offset: [0.03, -0.005, 0], mirror: LWRA}     # wrist bar, thumb side (radial styloid)
  RWRB: {segment: forearm, at: {forearm: [0, 0, -1]}, offset: [-0.03, -0.005, 0], mirror: LWRB}    # wrist bar, little-finger side (ulnar styloid)
  # right hand
  RFIN: {segment: hand, at: {hand: [0, 0, -0.8]}, offset: [0.02, -0.02, 0], mirror: LFIN}           # dorsum of the hand, below the 2nd metacarpal head
