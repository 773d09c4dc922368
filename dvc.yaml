# The pipeline on the bundled fixtures: `dvc repro` (`make run` runs it, then `mocap-ioc report`).
# Each stage is one `mocap-ioc` command reading its own section of params.yaml; its Rerun recording is a
# stage of its own, so that a change to the viewer redraws recordings without rerunning the science.
# Code deps are the pipeline modules each command imports, even from inside a function
# (tests/test_dvc_yaml.py checks that they cover them); `report` writes the one flat metrics file.
# retarget's and sample's outputs are `persist: true`: `dvc repro` leaves them in place instead of deleting them
# before the stage runs, so that with `parallel.partitioned: true` a rerun keeps the partitions of the takes whose
# inputs did not change (README "Tables partitioned by take"). The stages still replace every output they
# write by a rename, all or nothing. The price: DVC keeps no run cache for these two stages.
vars:
  - out: runs/fixtures
  - logs: datasets/fixtures/session_a.mcap datasets/fixtures/session_b.mcap

stages:
  ingest:
    cmd: mocap-ioc ingest ${logs} -o ${out}/ingest --params params.yaml --quiet
    deps:
      - datasets/fixtures/session_a.mcap
      - datasets/fixtures/session_b.mcap
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/human/person_check.py
      - pipeline/io/__init__.py
      - pipeline/io/c3d.py
      - pipeline/io/inputs.py
      - pipeline/io/lab_recording.py
      - pipeline/io/log_frame.py
      - pipeline/io/log_ingest.py
      - pipeline/io/log_tables.py
      - pipeline/io/manifest.py
      - pipeline/io/marker_grid.py
      - pipeline/io/markers_cdr.py
      - pipeline/io/mcap_reader.py
      - pipeline/io/message_schemas.py
      - pipeline/io/nexus_csv.py
      - pipeline/io/params_spec.py
      - pipeline/io/store.py
      - pipeline/io/yaml_safe.py
      - pipeline/parallel.py
      - pipeline/planning/__init__.py
      - pipeline/planning/settings.py
      - pipeline/retarget/__init__.py
      - pipeline/retarget/settings.py
      - pipeline/segment/__init__.py
      - pipeline/segment/settings.py
      - pipeline/stages/__init__.py
      - pipeline/stages/ingest.py
      - pipeline/stages/params.py
    params:
      - ingest
    outs:
      - ${out}/ingest/markers.parquet
      - ${out}/ingest/bodies.parquet
      - ${out}/ingest/static_markers.parquet
      - ${out}/ingest/ingest_report.json

  retarget:
    cmd: mocap-ioc retarget ${out}/ingest -o ${out}/retarget --params params.yaml --quiet
    deps:
      - ${out}/ingest/markers.parquet
      - ${out}/ingest/bodies.parquet
      - ${out}/ingest/static_markers.parquet
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/human/markersets.py
      - pipeline/human/mirror.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/manifest.py
      - pipeline/io/params_spec.py
      - pipeline/io/store.py
      - pipeline/io/yaml_safe.py
      - pipeline/parallel.py
      - pipeline/planning/__init__.py
      - pipeline/planning/settings.py
      - pipeline/retarget
      - pipeline/segment/__init__.py
      - pipeline/segment/settings.py
      - pipeline/stages/__init__.py
      - pipeline/stages/params.py
      - pipeline/stages/retarget.py
    params:
      - retarget
      - parallel.partitioned
    outs:  # persist: see the comment at the top
      - ${out}/retarget/subjects.parquet:
          persist: true
      - ${out}/retarget/joints.parquet:
          persist: true

  segment:
    cmd: mocap-ioc segment ${out}/retarget --bodies ${out}/ingest/bodies.parquet -o ${out}/segment --params params.yaml
    deps:
      - ${out}/retarget/subjects.parquet
      - ${out}/retarget/joints.parquet
      - ${out}/ingest/bodies.parquet
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/features/__init__.py
      - pipeline/features/context.py
      - pipeline/features/distance.py
      - pipeline/features/effort.py
      - pipeline/features/feature_vector.py
      - pipeline/features/kernel.py
      - pipeline/features/smoothness.py
      - pipeline/features/visibility.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/human/mirror.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/params_spec.py
      - pipeline/io/store.py
      - pipeline/io/yaml_safe.py
      - pipeline/parallel.py
      - pipeline/planning/__init__.py
      - pipeline/planning/settings.py
      - pipeline/retarget/__init__.py
      - pipeline/retarget/settings.py
      - pipeline/segment/__init__.py
      - pipeline/segment/context_table.py
      - pipeline/segment/demo_blocks.py
      - pipeline/segment/detection.py
      - pipeline/segment/receding.py
      - pipeline/segment/settings.py
      - pipeline/segment/splits.py
      - pipeline/segment/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/params.py
      - pipeline/stages/segment.py
    params:
      - segment
      - parallel.partitioned
    outs:
      - ${out}/segment/reaches.parquet
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet

  sample:
    cmd: mocap-ioc sample ${out}/segment -o ${out}/sample --params params.yaml
    deps:
      - ${out}/segment/reaches.parquet
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/evaluation/__init__.py
      - pipeline/evaluation/dtw.py
      - pipeline/evaluation/metrics.py
      - pipeline/features/__init__.py
      - pipeline/features/context.py
      - pipeline/features/distance.py
      - pipeline/features/effort.py
      - pipeline/features/feature_vector.py
      - pipeline/features/kernel.py
      - pipeline/features/smoothness.py
      - pipeline/features/visibility.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/human/mirror.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/params_spec.py
      - pipeline/io/store.py
      - pipeline/io/yaml_safe.py
      - pipeline/ioc/__init__.py
      - pipeline/ioc/bootstrap.py
      - pipeline/ioc/difference_scale.py
      - pipeline/ioc/matching.py
      - pipeline/ioc/matching_plan.py
      - pipeline/ioc/pi_irl.py
      - pipeline/ioc/plan_refinement.py
      - pipeline/ioc/quadratic_model.py
      - pipeline/ioc/sampling.py
      - pipeline/ioc/successive_elimination.py
      - pipeline/ioc/trajectory_matching.py
      - pipeline/parallel.py
      - pipeline/planning/__init__.py
      - pipeline/planning/boundary.py
      - pipeline/planning/finite_difference.py
      - pipeline/planning/noise.py
      - pipeline/planning/polish.py
      - pipeline/planning/reach.py
      - pipeline/planning/settings.py
      - pipeline/planning/stomp.py
      - pipeline/retarget/__init__.py
      - pipeline/retarget/settings.py
      - pipeline/segment/__init__.py
      - pipeline/segment/context_table.py
      - pipeline/segment/demo_blocks.py
      - pipeline/segment/detection.py
      - pipeline/segment/receding.py
      - pipeline/segment/settings.py
      - pipeline/segment/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/params.py
      - pipeline/stages/sample.py
    params:
      - sample
      - parallel.partitioned
    outs:  # persist: see the comment at the top
      - ${out}/sample/features.parquet:
          persist: true
      - ${out}/sample/samples_view.parquet:
          persist: true

  learn:
    cmd: mocap-ioc learn ${out}/sample --segment ${out}/segment -o ${out}/learn --params params.yaml
    deps:
      - ${out}/sample/features.parquet
      - ${out}/segment/reaches.parquet
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/evaluation/__init__.py
      - pipeline/evaluation/dtw.py
      - pipeline/evaluation/metrics.py
      - pipeline/features/__init__.py
      - pipeline/features/context.py
      - pipeline/features/distance.py
      - pipeline/features/effort.py
      - pipeline/features/feature_vector.py
      - pipeline/features/kernel.py
      - pipeline/features/smoothness.py
      - pipeline/features/visibility.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/human/mirror.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/lineage.py
      - pipeline/io/params_spec.py
      - pipeline/io/store.py
      - pipeline/io/yaml_safe.py
      - pipeline/ioc/__init__.py
      - pipeline/ioc/bootstrap.py
      - pipeline/ioc/difference_file.py
      - pipeline/ioc/difference_scale.py
      - pipeline/ioc/matching.py
      - pipeline/ioc/matching_plan.py
      - pipeline/ioc/pi_irl.py
      - pipeline/ioc/plan_refinement.py
      - pipeline/ioc/quadratic_model.py
      - pipeline/ioc/sampling.py
      - pipeline/ioc/successive_elimination.py
      - pipeline/ioc/trajectory_matching.py
      - pipeline/parallel.py
      - pipeline/planning/__init__.py
      - pipeline/planning/boundary.py
      - pipeline/planning/finite_difference.py
      - pipeline/planning/noise.py
      - pipeline/planning/polish.py
      - pipeline/planning/reach.py
      - pipeline/planning/settings.py
      - pipeline/planning/stomp.py
      - pipeline/retarget/__init__.py
      - pipeline/retarget/settings.py
      - pipeline/segment/__init__.py
      - pipeline/segment/context_table.py
      - pipeline/segment/demo_blocks.py
      - pipeline/segment/detection.py
      - pipeline/segment/receding.py
      - pipeline/segment/settings.py
      - pipeline/segment/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/learn.py
      - pipeline/stages/params.py
    params:
      - learn
      - planner
    outs:
      - ${out}/learn/weights.parquet
      - ${out}/learn/learn_curve.parquet
      - ${out}/learn/learn_metrics.json
    plots:
      - ${out}/learn/learn_curve.csv:
          cache: false
          x: iteration
          y: loss

  evaluate:
    cmd: mocap-ioc evaluate ${out}/segment ${out}/learn -o ${out}/evaluate --params params.yaml
    deps:
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - ${out}/learn/weights.parquet
      - ${out}/learn/learn_metrics.json
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/evaluation/__init__.py
      - pipeline/evaluation/dtw.py
      - pipeline/evaluation/figure.py
      - pipeline/evaluation/metrics.py
      - pipeline/evaluation/replan.py
      - pipeline/features/__init__.py
      - pipeline/features/context.py
      - pipeline/features/distance.py
      - pipeline/features/effort.py
      - pipeline/features/feature_vector.py
      - pipeline/features/kernel.py
      - pipeline/features/smoothness.py
      - pipeline/features/visibility.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/human/mirror.py
      - pipeline/human/reach_goal.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/lineage.py
      - pipeline/io/params_spec.py
      - pipeline/io/store.py
      - pipeline/io/weights_table.py
      - pipeline/io/yaml_safe.py
      - pipeline/parallel.py
      - pipeline/planning
      - pipeline/retarget/__init__.py
      - pipeline/retarget/settings.py
      - pipeline/segment/__init__.py
      - pipeline/segment/context_table.py
      - pipeline/segment/demo_blocks.py
      - pipeline/segment/detection.py
      - pipeline/segment/receding.py
      - pipeline/segment/settings.py
      - pipeline/segment/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/evaluate.py
      - pipeline/stages/params.py
    params:
      - evaluate
      - parallel.partitioned
      - planner
    outs:
      - ${out}/evaluate/evaluation.parquet
      - ${out}/evaluate/evaluation_paths.parquet
      - ${out}/evaluate/evaluate_metrics.json
    plots:
      - ${out}/evaluate/evaluate_plot.csv:
          cache: false
          x: method
          y: dtw_m

  predict:
    cmd: mocap-ioc predict ${out}/segment ${out}/learn -o ${out}/predict --params params.yaml
    deps:
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - ${out}/segment/reaches.parquet
      - ${out}/learn/weights.parquet
      - ${out}/learn/learn_metrics.json
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/evaluation/__init__.py
      - pipeline/evaluation/dtw.py
      - pipeline/evaluation/metrics.py
      - pipeline/features/__init__.py
      - pipeline/features/context.py
      - pipeline/features/distance.py
      - pipeline/features/effort.py
      - pipeline/features/feature_vector.py
      - pipeline/features/kernel.py
      - pipeline/features/smoothness.py
      - pipeline/features/visibility.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/human/mirror.py
      - pipeline/human/reach_goal.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/lineage.py
      - pipeline/io/msgdefs.py
      - pipeline/io/params_spec.py
      - pipeline/io/prediction_mcap.py
      - pipeline/io/store.py
      - pipeline/io/weights_table.py
      - pipeline/io/yaml_safe.py
      - pipeline/parallel.py
      - pipeline/planning
      - pipeline/prediction
      - pipeline/retarget/__init__.py
      - pipeline/retarget/settings.py
      - pipeline/segment/__init__.py
      - pipeline/segment/context_table.py
      - pipeline/segment/demo_blocks.py
      - pipeline/segment/detection.py
      - pipeline/segment/receding.py
      - pipeline/segment/settings.py
      - pipeline/segment/tables.py
      - pipeline/stages/__init__.py
      - pipeline/stages/params.py
      - pipeline/stages/predict.py
    params:
      - predict
    outs:
      - ${out}/predict/predictions.parquet
      - ${out}/predict/prediction_paths.parquet
      - ${out}/predict/predict_metrics.json
      - ${out}/predict/predictions.mcap
    plots:
      - ${out}/predict/predict_plot.csv:
          cache: false
          x: fraction
          y: learned

  ingest_recording:
    cmd: mocap-ioc view ${out}/ingest --save ${out}/ingest.rrd
    deps:
      - ${out}/ingest/markers.parquet
      - ${out}/ingest/bodies.parquet
      - ${out}/ingest/ingest_report.json
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/store.py
      - pipeline/parallel.py
      - pipeline/viz
    outs:
      - ${out}/ingest.rrd

  retarget_recording:
    cmd: mocap-ioc view ${out}/retarget --save ${out}/retarget.rrd
    deps:
      - ${out}/retarget/subjects.parquet
      - ${out}/retarget/joints.parquet
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/store.py
      - pipeline/parallel.py
      - pipeline/viz
    outs:
      - ${out}/retarget.rrd

  segment_recording:
    cmd: mocap-ioc view ${out}/segment --with ${out}/retarget --save ${out}/segment.rrd
    deps:
      - ${out}/segment/reaches.parquet
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - ${out}/retarget/subjects.parquet
      - ${out}/retarget/joints.parquet
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/store.py
      - pipeline/parallel.py
      - pipeline/viz
    outs:
      - ${out}/segment.rrd

  sample_recording:
    cmd: mocap-ioc view ${out}/sample --with ${out}/segment --save ${out}/sample.rrd
    deps:
      - ${out}/sample/features.parquet
      - ${out}/sample/samples_view.parquet
      - ${out}/segment/reaches.parquet
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/store.py
      - pipeline/parallel.py
      - pipeline/viz
    outs:
      - ${out}/sample.rrd

  learn_recording:
    cmd: mocap-ioc view ${out}/learn --save ${out}/learn.rrd
    deps:
      - ${out}/learn/weights.parquet
      - ${out}/learn/learn_curve.parquet
      - ${out}/learn/learn_metrics.json
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/store.py
      - pipeline/parallel.py
      - pipeline/viz
    outs:
      - ${out}/learn.rrd

  evaluate_recording:
    cmd: mocap-ioc view ${out}/evaluate --with ${out}/segment --save ${out}/evaluate.rrd
    deps:
      - ${out}/evaluate/evaluation.parquet
      - ${out}/evaluate/evaluation_paths.parquet
      - ${out}/evaluate/evaluate_metrics.json
      - ${out}/segment/reaches.parquet
      - ${out}/segment/demos.parquet
      - ${out}/segment/contexts.parquet
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/store.py
      - pipeline/parallel.py
      - pipeline/viz
    outs:
      - ${out}/evaluate.rrd

  predict_recording:
    cmd: mocap-ioc view ${out}/predict --with ${out}/segment --save ${out}/predict.rrd
    deps:
      - ${out}/predict/predictions.parquet
      - ${out}/predict/prediction_paths.parquet
      - ${out}/predict/predict_metrics.json
      - ${out}/segment/contexts.parquet
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/human/__init__.py
      - pipeline/human/body.py
      - pipeline/human/joints.py
      - pipeline/human/kinematics.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/store.py
      - pipeline/parallel.py
      - pipeline/viz
    outs:
      - ${out}/predict.rrd

  report:
    cmd: mocap-ioc report ${out} --metrics ${out}/report/metrics.json
    deps:
      - ${out}/ingest/ingest_report.json
      - ${out}/learn/weights.parquet
      - ${out}/learn/learn_metrics.json
      - ${out}/evaluate/evaluation.parquet
      - ${out}/predict/predict_metrics.json
      - datasets/fixtures/session_a.truth.json
      - datasets/fixtures/session_b.truth.json
      - pipeline/__init__.py
      - pipeline/cli.py
      - pipeline/errors.py
      - pipeline/evaluation/__init__.py
      - pipeline/evaluation/run_summary.py
      - pipeline/evaluation/truth.py
      - pipeline/io/__init__.py
      - pipeline/io/inputs.py
      - pipeline/io/lineage.py
      - pipeline/io/store.py
      - pipeline/parallel.py
      - pipeline/stages/__init__.py
      - pipeline/stages/report.py
    metrics:
      - ${out}/report/metrics.json:
          cache: false
