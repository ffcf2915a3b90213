"""The garment's example shapes: importing a delivery, mirroring one side, the tab's operators."""
