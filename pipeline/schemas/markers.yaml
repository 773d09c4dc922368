# Contract of the `markers` table (written by `mocap-ioc ingest`).
name: markers
version: "1"
row: one labelled marker of one subject in one frame of one take (take × frame × marker)
dense: every marker seen anywhere in a take has a row in every frame of that take; unseen is occluded
sorted_by: [take, frame, subject, marker]
frame: world, z up, metres (the log's units and up axis normalised by ingest)
fields:
  - name: take
    type: string
    unit: null
    meaning: the take (source log) the row comes from
  - name: time_ns
    type: int64
    unit: ns
    meaning: time since the start of the log (the earliest message time read from it)
  - name: frame
    type: int64
    unit: null
    meaning: index of this frame time among the take's distinct marker frame times, from 0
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
