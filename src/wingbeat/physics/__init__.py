"""The physics of one vehicle: joint, aerodynamics, planform, wing, body, the whole vehicle, wind (Sections 2-5)."""
