"""Making a garment's examples inside Blender: Blender's cloth takes the garment into a pose
(``simulate``), and a posed shape becomes the joint's example at that pose (``capture``)."""
