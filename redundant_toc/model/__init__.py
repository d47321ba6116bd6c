"""The arm: its URDF on Pinocchio (kinematics, dynamics, limits) and its link segments."""
