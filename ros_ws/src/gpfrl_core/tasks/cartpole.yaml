# The cart-pole task of the learning node (section 6.3.1): the learner of
# learners/cartpole_improved.yaml (appendix B as printed, learners/cartpole_appendix_b.yaml, diverges to NaN),
# failure at |x| >= 2.4 m or |theta| >= 12 degrees (r = -1, a terminal step), force in N.
task: cartpole
learner: cartpole_improved
settings: {x_limit: 2.4, theta_limit_deg: 12.0, force_max: 10.0}
