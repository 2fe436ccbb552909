"""The rigid-body system: the URDF, the Pinocchio model, and the force elements."""
