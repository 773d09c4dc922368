# Contract of the `reaches` table (written by `mocap-ioc segment`).
name: reaches
version: "1"
row: one reach, from rest to the grasp, of the active person
sorted_by: [take, active, t_start]
fields:
  - name: reach_id
    type: int64
    unit: null
    meaning: "id of the reach, unique in the table"
  - name: take
    type: string
    unit: null
    meaning: "the take"
  - name: active
    type: string
    unit: null
    meaning: "the reaching person"
  - name: passive
    type: string
    unit: null
    meaning: "the partner (empty if alone)"
  - name: object
    type: string
    unit: null
    meaning: "the target nearest to the hand at the grasp - an object's name, or partner_hand"
  - name: frame_start
    type: int64
    unit: null
    meaning: "first frame of the reach (joints table frame), the hand at rest"
  - name: frame_end
    type: int64
    unit: null
    meaning: "last frame of the reach (inclusive), the grasp"
  - name: t_start
    type: int64
    unit: ns
    meaning: "time_ns of frame_start"
  - name: t_end
    type: int64
    unit: ns
    meaning: "time_ns of frame_end"
  - name: method
    type: string
    unit: null
    meaning: "how the reach was found - speed (wrist-speed detection) or splits (a splits file)"
