"""The body guard: garment vertices kept outside the body, by modifiers Blender evaluates."""
