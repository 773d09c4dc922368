# Contract of the `static_markers` table (written by `mocap-ioc ingest`): the static (calibration) trial of
# each take that names one (manifest `static:` or `ingest --static`), with the columns of `markers`.
name: static_markers
version: "1"
row: one labelled marker of one subject in one frame of the static trial of one motion take (take × frame × marker)
dense: every marker of the static trial has a row in every one of its frames; unseen is occluded; empty when no take has a static trial
sorted_by: [take, frame, subject, marker]
frame: world, z up, metres (the log's units and up axis normalised by ingest)
fields:
  - name: take
    type: string
    unit: null
    meaning: the MOTION take whose static trial this is (a static trial named by several takes is repeated under each)
  - name: time_ns
    type: int64
    unit: ns
    meaning: time since the start of the static trial (its earliest message time)
  - name: frame
    type: int64
    unit: null
    meaning: index of this frame time among the static trial's distinct marker frame times, from 0
  - name: subject
    type: string
    unit: null
    meaning: the person or object the marker is on (manifest subject name)
  - name: marker
    type: string
    unit: null
    meaning: marker label within the subject (the log's name without the subject prefix)
  - name: x
    type: double
    unit: m
    meaning: position, world x
  - name: y
    type: double
    unit: m
    meaning: position, world y
  - name: z
    type: double
    unit: m
    meaning: position, world z (up)
  - name: occluded
    type: bool
    unit: null
    meaning: true if the marker was missing from the frame or NaN; x, y, z are then NaN
