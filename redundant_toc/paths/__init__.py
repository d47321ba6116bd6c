"""Paths: task paths r(s) in the task space, and joint paths q(s) (the JointPath contract)."""
