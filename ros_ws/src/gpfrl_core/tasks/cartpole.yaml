# The cart-pole task of the learning node (section 6.3.1): the learner of
# learners/cartpole_refined.yaml (from zero weights; benchmarks/cartpole.py variant `refined`:
# learners/cartpole_improved.yaml with the basis functions of eq. 5.6, three theta_dot
# functions, gamma 0.995; appendix B as printed, learners/cartpole_appendix_b.yaml, diverges to
# NaN), failure at |x| >= 2.4 m or |theta| >= 12 degrees (r = -1, a terminal step), force in N.
task: cartpole
learner: cartpole_refined
settings: {x_limit: 2.4, theta_limit_deg: 12.0, force_max: 10.0}
