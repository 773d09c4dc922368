# Contract of the `features` table (written by `mocap-ioc sample`).
name: features
version: "1"
row: one trajectory of one demonstration (demo × sample); sample 0 is the demonstration itself
sorted_by: [take, demo_id, sample]
fields:
  - {name: demo_id, type: int64, unit: null, meaning: the demonstration (demos.demo_id)}
  - {name: reach_id, type: int64, unit: null, meaning: the reach it was cut from (reaches.reach_id)}
  - {name: take, type: string, unit: null, meaning: the take of the reach}
  - {name: sample, type: int64, unit: null, meaning: "0 = the demonstration, 1..K = its perturbations τ + ε, ε ~ N(0, σ² R⁻¹)"}
  - {name: distance/pelvis-pelvis, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/pelvis-pelvis (pipeline.features)"}
  - {name: distance/pelvis-wrist, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/pelvis-wrist (pipeline.features)"}
  - {name: distance/pelvis-elbow, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/pelvis-elbow (pipeline.features)"}
  - {name: distance/pelvis-shoulder, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/pelvis-shoulder (pipeline.features)"}
  - {name: distance/wrist-pelvis, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/wrist-pelvis (pipeline.features)"}
  - {name: distance/wrist-wrist, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/wrist-wrist (pipeline.features)"}
  - {name: distance/wrist-elbow, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/wrist-elbow (pipeline.features)"}
  - {name: distance/wrist-shoulder, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/wrist-shoulder (pipeline.features)"}
  - {name: distance/elbow-pelvis, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/elbow-pelvis (pipeline.features)"}
  - {name: distance/elbow-wrist, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/elbow-wrist (pipeline.features)"}
  - {name: distance/elbow-elbow, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/elbow-elbow (pipeline.features)"}
  - {name: distance/elbow-shoulder, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/elbow-shoulder (pipeline.features)"}
  - {name: distance/shoulder-pelvis, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/shoulder-pelvis (pipeline.features)"}
  - {name: distance/shoulder-wrist, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/shoulder-wrist (pipeline.features)"}
  - {name: distance/shoulder-elbow, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/shoulder-elbow (pipeline.features)"}
  - {name: distance/shoulder-shoulder, type: double, unit: "s (Σ φ δt of a dimensionless proximity)", meaning: "Φ = Σ_i φ(q_i) δt of feature distance/shoulder-shoulder (pipeline.features)"}
  - {name: visibility/pelvis, type: double, unit: "s", meaning: "Φ = Σ_i φ(q_i) δt of feature visibility/pelvis (pipeline.features)"}
  - {name: visibility/shoulder_r, type: double, unit: "s", meaning: "Φ = Σ_i φ(q_i) δt of feature visibility/shoulder_r (pipeline.features)"}
  - {name: visibility/shoulder_l, type: double, unit: "s", meaning: "Φ = Σ_i φ(q_i) δt of feature visibility/shoulder_l (pipeline.features)"}
  - {name: visibility/elbow_r, type: double, unit: "s", meaning: "Φ = Σ_i φ(q_i) δt of feature visibility/elbow_r (pipeline.features)"}
  - {name: visibility/elbow_l, type: double, unit: "s", meaning: "Φ = Σ_i φ(q_i) δt of feature visibility/elbow_l (pipeline.features)"}
  - {name: visibility/wrist_r, type: double, unit: "s", meaning: "Φ = Σ_i φ(q_i) δt of feature visibility/wrist_r (pipeline.features)"}
  - {name: visibility/wrist_l, type: double, unit: "s", meaning: "Φ = Σ_i φ(q_i) δt of feature visibility/wrist_l (pipeline.features)"}
  - {name: effort/displacement, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature effort/displacement (pipeline.features)"}
  - {name: effort/potential, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature effort/potential (pipeline.features)"}
  - {name: effort/discomfort, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature effort/discomfort (pipeline.features)"}
  - {name: smoothness/joint-length, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature smoothness/joint-length (pipeline.features)"}
  - {name: smoothness/joint-velocity, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature smoothness/joint-velocity (pipeline.features)"}
  - {name: smoothness/joint-acceleration, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature smoothness/joint-acceleration (pipeline.features)"}
  - {name: smoothness/joint-jerk, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature smoothness/joint-jerk (pipeline.features)"}
  - {name: smoothness/wrist-length, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature smoothness/wrist-length (pipeline.features)"}
  - {name: smoothness/wrist-velocity, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature smoothness/wrist-velocity (pipeline.features)"}
  - {name: smoothness/wrist-acceleration, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature smoothness/wrist-acceleration (pipeline.features)"}
  - {name: smoothness/wrist-jerk, type: double, unit: "s (Σ φ δt)", meaning: "Φ = Σ_i φ(q_i) δt of feature smoothness/wrist-jerk (pipeline.features)"}
