"""``sandstorm study``: one-at-a-time sweeps of the knobs that trade accuracy for time.

    spec       STUDY.toml: base scene, overrides, knobs with values and a reference, statistics
    knobs      each knob: a value -> a scene derived from the reference scene
    plan       the sweep points (the reference, then one knob moved at a time)
    runner     the points as ``sandstorm run`` subprocesses, up to ``jobs`` at once
    metrics    the quantities of interest of a run, with uncertainties
    table      errors against the reference, cost, the printed table and the CSV
    pareto     the Pareto front of error against cost
    plot       |error| against wall time per QoI
    cli        the command
"""
