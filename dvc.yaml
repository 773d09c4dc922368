# The pipeline on the bundled fixtures: `dvc repro` (README's first quick-start command runs it).
# Each stage is one `mocap-ioc` command reading its own section of params.yaml, and saves a Rerun
# recording of its output beside it.
vars:
  - out: runs/fixtures
  - logs: datasets/fixtures/session_a.mcap datasets/fixtures/session_b.mcap

stages:
  ingest:
    cmd:
      - mocap-ioc ingest ${logs} -o ${out}/ingest --params params.yaml --quiet
      - mocap-ioc view ${out}/ingest --save ${out}/ingest.rrd
    deps:
      - datasets/fixtures/session_a.mcap
      - datasets/fixtures/session_b.mcap
      - pipeline/io
      - pipeline/stages/ingest.py
    params:
      - ingest
    outs:
      - ${out}/ingest/markers.parquet
      - ${out}/ingest/bodies.parquet
      - ${out}/ingest/ingest_report.json
      - ${out}/ingest.rrd

  retarget:
    cmd:
      - mocap-ioc retarget ${out}/ingest -o ${out}/retarget --params params.yaml --quiet
      - mocap-ioc view ${out}/retarget --save ${out}/retarget.rrd
    deps:
      - ${out}/ingest/markers.parquet
      - ${out}/ingest/bodies.parquet
      - ${out}/ingest/static_markers.parquet
      - pipeline/human
      - pipeline/retarget
      - pipeline/stages/retarget.py
      - schemas/markersets
    params:
      - retarget
    outs:
      - ${out}/retarget/subjects.parquet
      - ${out}/retarget/joints.parquet
      - ${out}/retarget.rrd

  segment:
    cmd:
      - mocap-ioc segment ${out}/retarget --bodies ${out}/ingest/bodies.parquet -o ${out}/segment --params params.yaml
      - mocap-ioc view ${out}/segment --with ${out}/retarget --save ${out}/segment.rrd
    deps:
      - ${out}/retarget/subjects.parquet
      - ${out}/retarget/joints.parquet
      - ${out}/ingest/bodies.parquet
      - pipeline/segment
      - pipeline/stages/segment.py
    params:
      - segment
    outs:
      - ${out}/segment/reaches.parquet
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - ${out}/segment.rrd

  sample:
    cmd:
      - mocap-ioc sample ${out}/segment -o ${out}/sample --params params.yaml
      - mocap-ioc view ${out}/sample --with ${out}/segment --save ${out}/sample.rrd
    deps:
      - ${out}/segment/reaches.parquet
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - pipeline/features
      - pipeline/planning/noise.py
      - pipeline/ioc/sampling.py
      - pipeline/stages/sample.py
    params:
      - sample
    outs:
      - ${out}/sample/features.parquet
      - ${out}/sample/samples_view.parquet
      - ${out}/sample.rrd

  learn:
    cmd:
      - mocap-ioc learn ${out}/sample --segment ${out}/segment -o ${out}/learn --params params.yaml
      - mocap-ioc view ${out}/learn --save ${out}/learn.rrd
    deps:
      - ${out}/sample/features.parquet
      - ${out}/segment/reaches.parquet
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - pipeline/ioc
      - pipeline/planning
      - pipeline/stages/learn.py
    params:
      - learn
    outs:
      - ${out}/learn/weights.parquet
      - ${out}/learn/learn_curve.parquet
      - ${out}/learn.rrd
    metrics:
      - ${out}/learn/learn_metrics.json:
          cache: false
    plots:
      - ${out}/learn/learn_curve.csv:
          cache: false
          x: iteration
          y: loss

  evaluate:
    cmd:
      - mocap-ioc evaluate ${out}/segment ${out}/learn -o ${out}/evaluate --params params.yaml
      - mocap-ioc view ${out}/evaluate --with ${out}/segment --save ${out}/evaluate.rrd
    deps:
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - ${out}/learn/weights.parquet
      - ${out}/learn/learn_metrics.json
      - pipeline/evaluation
      - pipeline/planning
      - pipeline/stages/evaluate.py
    params:
      - evaluate
    outs:
      - ${out}/evaluate/evaluation.parquet
      - ${out}/evaluate/evaluation_paths.parquet
      - ${out}/evaluate.rrd
    metrics:
      - ${out}/evaluate/evaluate_metrics.json:
          cache: false
    plots:
      - ${out}/evaluate/evaluate_plot.csv:
          cache: false
          x: method
          y: dtw_m
