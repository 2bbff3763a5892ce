# Appendix D as printed: its learner, per-region rewards, no progress term.
task: khepera_avoidance
learner: khepera_appendix_d
settings: {clustering: mean, threshold: 0.15, reward: per_region, progress: 0.0,
           max_wheel_speed: 0.0833, output_scale: 12000.0}
