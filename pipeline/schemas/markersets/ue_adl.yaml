# UE ADL reaching set (MiaH-kin/UE_ADLdatabase, San Francisco State University, 2021, MIT licence; the shared copy
# is ../shared/data/real/ue_adl_reaching/): 4-marker clusters on each shoulder, upper arm, forearm and hand,
# fingertips and sternum in every trial; anatomical landmarks only in the static trial (ADLnnn_static.csv).
# Labels exactly as in the Vicon Nexus CSV export (prefix "ADLnnn:" is the subject).
#
# The model is the right arm; the left arm's markers come in through `mirror` for left reaches (FL/AL trials).
# Cluster markers (`cluster:`) have no default place on their segment: the calibration on the static trial puts
# them where they are seen (CAST, Cappozzo et al. 1995). The model has no scapula or clavicle, so the shoulder
# clusters ride the thorax and weigh little (they rise with the arm); it has no pronation, so the forearm
# cluster, which turns with the radius, weighs little too.
#
# Joint centres (pipeline/retarget/cast.py): built in the static trial, expressed in their cluster's frame by a
# least-squares rigid fit, rebuilt in every motion frame.
#   elbow  = midpoint of the epicondyles RLEP/RMEP, carried by the upper-arm cluster;
#   wrist  = midpoint of the styloids RSPR/RSPU, carried by the forearm cluster;
#   shoulder = midway between the greater tubercle RGTH and the shoulder cluster's centroid, 2 cm lower, carried
#     by the shoulder cluster. The static trial has no acromion landmark, and the clusters do not sit on the
#     acromion: in all three static trials their centroids are 4-5 cm medial and 2-4 cm behind RGTH, at its
#     height, and 0.29-0.31 m apart where the tubercles are 0.37 m apart; the usual "5-7 cm below the acromion"
#     would put both shoulder centres inside the neck base. The humeral head centre lies medial and posterior
#     to the tubercle by about its radius (~2.5 cm), which the midpoint gives. A choice, measured against the
#     lab's shoulder angles in README ("Measured against the lab");
#   elbow axis = RLEP and RMEP, carried by the upper-arm cluster, followed at 4 cm either side of the elbow
#     centre along the model's hinge axis, so the hinge lines up with the epicondyles (not only with
#     whatever best bends the forearm); their spacing is fixed, so only their direction counts;
#   hand point = RFB, undocumented: ~10 cm distal to the wrist centre on the back of the hand in every static
#     trial, read here as the knuckles (metacarpal heads), where the model's hand segment ends.
# RTHUM (the thumb, by its place) is not used.
name: ue_adl
description: UE ADL seated reaching, clusters on shoulder, upper arm, forearm and hand, sternum, fingertip (CAST with a static trial).
markers:
  STRN: {segment: thorax, placed: true}
  RSHO1: {segment: thorax, cluster: RSHO, weight: 0.3, mirror: LSHO1}
  RSHO2: {segment: thorax, cluster: RSHO, weight: 0.3, mirror: LSHO2}
  RSHO3: {segment: thorax, cluster: RSHO, weight: 0.3, mirror: LSHO3}
  RSHO4: {segment: thorax, cluster: RSHO, weight: 0.3, mirror: LSHO4}
  LSHO1: {segment: thorax, cluster: LSHO, weight: 0.3, mirror: RSHO1}
  LSHO2: {segment: thorax, cluster: LSHO, weight: 0.3, mirror: RSHO2}
  LSHO3: {segment: thorax, cluster: LSHO, weight: 0.3, mirror: RSHO3}
  LSHO4: {segment: thorax, cluster: LSHO, weight: 0.3, mirror: RSHO4}
  RUAR1: {segment: upper_arm, cluster: RUAR, weight: 1.0, mirror: LUAR1}
  RUAR2: {segment: upper_arm, cluster: RUAR, weight: 1.0, mirror: LUAR2}
  RUAR3: {segment: upper_arm, cluster: RUAR, weight: 1.0, mirror: LUAR3}
  RUAR4: {segment: upper_arm, cluster: RUAR, weight: 1.0, mirror: LUAR4}
  RLAR1: {segment: forearm, cluster: RLAR, weight: 0.3, mirror: LLAR1}
  RLAR2: {segment: forearm, cluster: RLAR, weight: 0.3, mirror: LLAR2}
  RLAR3: {segment: forearm, cluster: RLAR, weight: 0.3, mirror: LLAR3}
  RLAR4: {segment: forearm, cluster: RLAR, weight: 0.3, mirror: LLAR4}
  RHAN1: {segment: hand, cluster: RHAN, weight: 0.5, mirror: LHAN1}
  RHAN2: {segment: hand, cluster: RHAN, weight: 0.5, mirror: LHAN2}
  RHAN3: {segment: hand, cluster: RHAN, weight: 0.5, mirror: LHAN3}
  RHAN4: {segment: hand, cluster: RHAN, weight: 0.5, mirror: LHAN4}
  RFTP: {segment: hand, placed: true, weight: 0.5, mirror: LFTP}   # index fingertip
landmarks:   # static trial only
  RLEP: {cluster: RUAR, mirror: LLEP}   # lateral epicondyle
  RMEP: {cluster: RUAR, mirror: LMEP}   # medial epicondyle
  RSPR: {cluster: RLAR, mirror: LSPR}   # radial styloid
  RSPU: {cluster: RLAR, mirror: LSPU}   # ulnar styloid
  RFB: {cluster: RHAN, mirror: LFB}   # undocumented; see above
  RGTH: {cluster: RUAR, mirror: LGTH}   # greater tubercle of the humerus
  LGTH: {cluster: LSHO, mirror: RGTH}   # the other shoulder's, for its centre (the model has no left arm)
joint_centres:
  RSJC: {segment: upper_arm, offset: [0, 0, 0], from: [RGTH, RSHO], shift: [0, 0, -0.02], cluster: RSHO, mirror: LSJC}
  LSJC: {segment: thorax, at: {trunk: [0, 0, 1], shoulder_width: [0, 0.5, 0]}, from: [LGTH, LSHO], shift: [0, 0, -0.02], cluster: LSHO, mirror: RSJC}
  RLEA: {segment: upper_arm, at: {upper_arm: [0, 0, -1]}, offset: [0, -0.04, 0], from: [RLEP], cluster: RUAR, mirror: LLEA}
  RMEA: {segment: upper_arm, at: {upper_arm: [0, 0, -1]}, offset: [0, 0.04, 0], from: [RMEP], cluster: RUAR, mirror: LMEA}
  REJC: {segment: upper_arm, at: {upper_arm: [0, 0, -1]}, from: [RLEP, RMEP], cluster: RUAR, mirror: LEJC}
  RWJC: {segment: forearm, at: {forearm: [0, 0, -1]}, from: [RSPR, RSPU], cluster: RLAR, mirror: LWJC}
  RHND: {segment: hand, at: {hand: [0, 0, -1]}, from: [RFB], cluster: RHAN, weight: 0.5, mirror: LHND}
