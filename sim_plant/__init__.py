"""The simulated differential-drive robot: the paper's rigid-body dynamics
(eqs 13-16) with its two DC motors (eqs 17-18). No ROS in here."""
