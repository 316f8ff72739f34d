"""smasense: self-sensing of shape-memory-alloy wire actuators.

Sub-packages: ``rig`` (the simulated rig), ``logs`` (raw-log format), ``tracking`` (MLflow helpers).
"""

__version__ = "0.1.0"
