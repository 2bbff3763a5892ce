# Khepera III obstacle avoidance, as appendix D programs it (Tables 6.3 and 6.4).
# Inputs are the four clustered IR regions, normalised to [0, 1] (raw / 4000).
# Two membership functions per region: far (left shoulder at 0.2) and near (right shoulder
# at 0.4), sd 0.08; 16 rules by product. Four agents, one per behaviour; wheel speeds are
# gain * sum_k A_k P_k with appendix D's behaviour vectors and SPEEDMAX = 12000 firmware
# units (the learning node converts to m/s). Agent k is rewarded -1 when its own region
# reads >= 0.15 (the node computes that reward).
inputs:
  - name: front
    mfs: &far_near
      - {shape: left, centre: 0.2, sigma: 0.08}
      - {shape: right, centre: 0.4, sigma: 0.08}
  - {name: back, mfs: *far_near}
  - {name: left, mfs: *far_near}
  - {name: right, mfs: *far_near}
agents: [forward, backward, turn_left, turn_right]
firing: {tnorm: product}
actor: {alpha: 7.0, s_function: logistic, gradient: code, clamp: [-5.0, 5.0]}
critic: {beta: 0.03, gamma: 0.95, direction: printed, clamp: [-10.0, 10.0]}
exploration: {width: none}
selection:
  kind: behaviour_mix
  behaviours: [[2.5, 2.5], [-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0]]
  gain: 12000.0
