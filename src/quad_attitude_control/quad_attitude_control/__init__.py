"""IT2 fuzzy + FOPID attitude control law and the controller node."""
