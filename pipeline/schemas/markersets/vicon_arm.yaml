# The 43 right shoulder and arm markers of the pyomeca Vicon reach-to-box recording
# (../shared/data/real/pyomeca_markers_analogs.c3d, subject prefix "Daphnee:"), labels exactly as in the file.
#
# Offsets are in the segment's joint frame with the body at q = 0 (x forward, y left, z up, arm hanging,
# palm facing the midline, thumb forward): `at` multiplies segment lengths, `offset` is a constant (m).
# Frame origins: pelvis = hip-joint-centre midpoint; thorax = lumbosacral joint, neck base at trunk·z, right
# shoulder centre at trunk·z − shoulder_width/2·y; upper_arm = shoulder centre; forearm = elbow centre;
# hand = wrist centre. Clavicle and scapula are not modelled: their markers ride the thorax and, since they
# glide with the arm, weigh less. Names have no left/right counterpart except the pelvis and sternum pairs.
name: vicon_arm
description: Vicon right shoulder/arm set of the pyomeca reach-to-box C3D (43 markers).
markers:
  # pelvis
  ASISr: {segment: pelvis, offset: [0.05, -0.125, 0.075], mirror: ASISl}   # right anterior superior iliac spine
  ASISl: {segment: pelvis, offset: [0.05, 0.125, 0.075], mirror: ASISr}    # left anterior superior iliac spine
  PSISr: {segment: pelvis, offset: [-0.11, -0.045, 0.095], mirror: PSISl}  # right posterior superior iliac spine
  PSISl: {segment: pelvis, offset: [-0.11, 0.045, 0.095], mirror: PSISr}   # left posterior superior iliac spine
  # sternum and spine
  STER: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [0.05, 0, 0]}                    # jugular (suprasternal) notch
  STERr: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [0.05, -0.02, 0.015], mirror: STERl}  # manubrium, right of the notch
  STERl: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [0.05, 0.02, 0.015], mirror: STERr}   # manubrium, left of the notch
  XIPH: {segment: thorax, at: {trunk: [0, 0, 0.6]}, offset: [0.08, 0, 0]}                  # xiphoid process
  T1: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [-0.10, 0, 0.01]}                  # spinous process of T1
  T10: {segment: thorax, at: {trunk: [0, 0, 0.6]}, offset: [-0.11, 0, 0]}                  # spinous process of T10
  # clavicle (medial to lateral)
  CLAV_SC: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [0.04, -0.04, 0.04], weight: 0.5}   # sternoclavicular joint
  CLAVm: {segment: thorax, at: {trunk: [0, 0, 1]}, offset: [0.04, -0.07, 0.04], weight: 0.5}     # medial clavicle
  CLAV_ant: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [0.03, 0.10, 0.025], weight: 0.5}   # anterior clavicle
  CLAV_post: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [0.0, 0.09, 0.06], weight: 0.5}    # posterior clavicle
  CLAVl: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [0.0, 0.06, 0.055], weight: 0.5}       # lateral clavicle
  CLAV_AC: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [0.0, 0.035, 0.05], weight: 0.5}     # acromioclavicular joint
  # scapula
  ACRO_tip: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [0.0, -0.005, 0.04], weight: 0.5}   # tip of the acromion
  SCAP_AA: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [-0.035, -0.01, 0.035], weight: 0.2} # acromial angle
  SCAPl: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [-0.07, 0.0, 0.035], weight: 0.2}      # spine of the scapula, lateral
  SCAPm: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [-0.10, 0.03, 0.035], weight: 0.2}     # spine of the scapula, medial
  SCAP_CP: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [0.02, 0.06, 0.02], weight: 0.2}     # coracoid process
  SCAP_RS: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [-0.14, 0.07, 0.02], weight: 0.2}    # root of the scapular spine
  SCAP_SA: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [-0.12, 0.06, 0.05], weight: 0.2}    # superior angle
  SCAP_IA: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, -0.5, 0]}, offset: [-0.13, 0.05, -0.11], weight: 0.2}   # inferior angle
  # humerus
  DELT: {segment: upper_arm, at: {upper_arm: [0, 0, -0.3]}, offset: [0.03, -0.04, 0]}      # deltoid tuberosity, anterolateral
  ARMl: {segment: upper_arm, at: {upper_arm: [0, 0, -0.5]}, offset: [0, -0.045, 0]}        # lateral mid upper arm
  ARMm: {segment: upper_arm, at: {upper_arm: [0, 0, -0.75]}, offset: [0.01, 0.04, 0]}      # medial upper arm
  ARMp_up: {segment: upper_arm, at: {upper_arm: [0, 0, -0.6]}, offset: [-0.05, -0.01, 0]}  # posterior upper arm, proximal
  ARMp_do: {segment: upper_arm, at: {upper_arm: [0, 0, -0.8]}, offset: [-0.045, -0.01, 0]} # posterior upper arm, distal
  EPICl: {segment: upper_arm, at: {upper_arm: [0, 0, -1]}, offset: [0, -0.033, 0]}         # lateral epicondyle
  EPICm: {segment: upper_arm, at: {upper_arm: [0, 0, -1]}, offset: [0, 0.033, 0]}          # medial epicondyle
  # forearm (pronation is not a degree of freedom of the model, so forearm markers weigh less)
  LARM_elb: {segment: forearm, offset: [-0.025, 0, -0.02], weight: 0.5}                        # olecranon, behind the elbow
  LARMm: {segment: forearm, at: {forearm: [0, 0, -0.4]}, offset: [0, 0.03, 0], weight: 0.5}   # medial forearm
  LARMl: {segment: forearm, at: {forearm: [0, 0, -0.4]}, offset: [0, -0.035, 0], weight: 0.5} # lateral forearm
  LARM_ant: {segment: forearm, at: {forearm: [0, 0, -0.6]}, offset: [0.035, 0, 0], weight: 0.5} # anterior (radial) forearm
  STYLr: {segment: forearm, at: {forearm: [0, 0, -1]}, offset: [0.025, 0, 0]}                 # radial styloid
  STYLr_up: {segment: forearm, at: {forearm: [0, 0, -0.85]}, offset: [0.02, -0.01, 0], weight: 0.5}  # radius, above the styloid
  STYLu: {segment: forearm, at: {forearm: [0, 0, -1]}, offset: [-0.025, 0, 0]}                # ulnar styloid
  # hand
  WRIST: {segment: hand, offset: [0, -0.02, -0.01]}                                    # dorsal wrist, over the carpus
  INDEX: {segment: hand, at: {hand: [0, 0, -0.8]}, offset: [0.02, -0.01, 0]}           # head of the 2nd metacarpal
  LASTC: {segment: hand, at: {hand: [0, 0, -0.75]}, offset: [-0.025, -0.01, 0]}        # head of the 5th metacarpal
  MEDH: {segment: hand, at: {hand: [0, 0, -0.4]}, offset: [-0.03, 0, 0]}               # ulnar (medial) side of the hand
  LATH: {segment: hand, at: {hand: [0, 0, -0.4]}, offset: [0.03, 0, 0]}                # radial (lateral) side of the hand
