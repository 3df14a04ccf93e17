"""The experiment over the bus: the collector that drives the workers (``collector``) and
the commands that use it (``collect``, ``learn``, ``novel``, ``demo``, ``demo_tools``, the
main job ``main_job``), with the notebook helpers (``data``: a run as a DataFrame; ``gym``:
one behavior per step as a gymnasium environment)."""
