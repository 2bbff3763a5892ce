"""Plants as plain seedable classes with ``reset`` and ``step`` and no I/O (no ROS).

Each plant's dynamics are kernels (see :mod:`gpfrl_core.jit`) over a state array and a
parameter tuple, so the plant nodes, the classes and the compiled benchmark loops integrate
the very same equations.
"""
