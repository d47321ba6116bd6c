"""Redundancy resolution: a task path and a start configuration become a joint path."""
