"""3-DoF quadrotor stand model and the plant_sim node."""
