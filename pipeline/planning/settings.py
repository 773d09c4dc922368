"""The planner's parameters and their defaults, apart from the planner so that a stage's ``--help``
lists them without loading it."""

#: the planner's parameters, as the ``evaluate`` section names them
PLANNER_DEFAULTS = {
    "stomp_iterations": 100,
    "stomp_rollouts": 15,
    "stomp_sigma": 0.05,  # exploration noise as a fraction of each joint's range
    "control_weight": 1e-6,  # ½ w ‖Aθ‖², so that "zero" weights still plan the smoothest reach
    "polish_iterations": 200,
}
