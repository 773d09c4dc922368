# Contract of the `learn_curve` table (written by `mocap-ioc learn`).
name: learn_curve
version: "1"
row: one L-BFGS-B iteration of the PI-IRL fit
fields:
  - {name: iteration, type: int64, unit: null, meaning: iteration number from 1}
  - {name: loss, type: double, unit: null, meaning: "L(w) = Σ_d log(1 + Σ_k exp(−wᵀΔΦ_{d,k})) + λ‖w‖₁ after the iteration"}
