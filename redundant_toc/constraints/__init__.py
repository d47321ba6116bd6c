"""Path constraints: each turns the joint path on a grid into phase-plane rows."""
