"""Motion from another skeleton onto the garment's armature: bone maps, rest-pose correction, the panel."""
