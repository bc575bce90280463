"""The controller of the paper's Fig. 2, with no ROS in it: the fuzzy engine
and rule tables, steering laws, velocity loops, dead reckoning, baselines,
references, scenarios, metrics and presets. Imports nothing from any
higher layer or any ROS package (test_layers.py)."""
