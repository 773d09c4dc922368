# Contract of the `bodies` table (written by `mocap-ioc ingest`).
name: bodies
version: "1"
row: the pose of one rigid body (a person's segment or an object) at one sample time of one take
sparse: only observed, finite poses have rows; a missing sample is a missing row
sorted_by: [take, subject, body, time_ns]
frame: world, z up, metres; the pose maps body coordinates to world coordinates
fields:
  - name: take
    type: string
    unit: null
    meaning: the take (source log) the row comes from
  - name: time_ns
    type: int64
    unit: ns
    meaning: time since the start of the log (the earliest message time read from it)
  - name: subject
    type: string
    unit: null
    meaning: the person or object the body belongs to (manifest subject name)
  - name: body
    type: string
    unit: null
    meaning: rigid body / segment name within the subject (the subject's own name for a single-body object)
  - name: x
    type: double
    unit: m
    meaning: body origin, world x
  - name: y
    type: double
    unit: m
    meaning: body origin, world y
  - name: z
    type: double
    unit: m
    meaning: body origin, world z (up)
  - name: qx
    type: double
    unit: null
    meaning: orientation quaternion, x (Hamilton, body to world, unit norm)
  - name: qy
    type: double
    unit: null
    meaning: orientation quaternion, y
  - name: qz
    type: double
    unit: null
    meaning: orientation quaternion, z
  - name: qw
    type: double
    unit: null
    meaning: orientation quaternion, w (scalar)
