"""At the edge: problem files, atomic outputs, trajectory files, shipped data."""
